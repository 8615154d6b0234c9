"""``python -m rus_cli ARGS`` is ``rus2 ARGS``."""

from rus_cli.cli import main

if __name__ == '__main__':   # imported (the layout tests import every module): do nothing
    main()
