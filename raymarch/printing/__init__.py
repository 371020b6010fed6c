"""From a drawn scene to a file a printer takes: watertight meshes of sheets and solids."""
