"""``python -m ftc_core.figures``: render the paper's figures."""
from . import main

main()
