"""Input and output: PNG writing and metadata, atomic files, images, encoders and the frame pipeline."""
