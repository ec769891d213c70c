"""Generated assets: the brick models (visual and collision meshes, URDFs) built from the catalogue.

Pure numpy and the standard library; ``python -m legocli.assets.bricks`` writes ``urdf/bricks/``.
"""
