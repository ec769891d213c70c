"""The robot and brick models: shipped in the wheel as the data package ``legocli.urdf`` (see legocli/resources.py)."""
