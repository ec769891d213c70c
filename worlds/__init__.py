"""The shipped world files: in the wheel as the data package ``legocli.worlds`` (see legocli/resources.py)."""
