"""The paper's figures: panels laid out with captions, rendered through the GL passes."""
