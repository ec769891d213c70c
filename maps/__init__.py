"""The shipped map.txt files: in the wheel as the data package ``legocli.maps`` (see legocli/resources.py)."""
