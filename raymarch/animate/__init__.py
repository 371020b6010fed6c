"""Animations: sweeps and keyframes rendered frame by frame into folders, GIF, APNG, WebP or MP4."""
