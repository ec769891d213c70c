"""`python -m legocli` entry point."""

from legocli.cli import main

if __name__ == "__main__":
    main()
