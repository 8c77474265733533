"""``python -m torqued`` runs the benchmark (``python -m torqued.bench``)."""

from .bench import main

main()
