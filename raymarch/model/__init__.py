"""Descriptions with no GL: surfaces, scenes, cameras, tracing settings, keyframes, planes and curves, navigation."""
