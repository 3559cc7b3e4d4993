"""Scientific studies whose results the docs quote; each is run as `python -m studies.<name>`
from the repository root and writes its data file under docs/data (studies/README.md)."""
