"""``python -m paretogait`` runs the command line."""

from paretogait.cli import main

main()
