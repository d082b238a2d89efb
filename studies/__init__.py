"""The studies that reproduce and extend the thesis's figures and tables: scripts that write the
pages of docs/ (run from the repository's root as ``python studies/NAME.py`` or
``python -m studies.NAME``). Not part of the installed package."""
