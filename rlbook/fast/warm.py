"""``python -m rlbook.fast.warm``: the warm-up's first name, kept so that the commands already
written down keep working. It hands the command on, by module name, to ``python -m rlbook.warmup``
(``rlbook/warmup.py``), which compiles through ``rl.run`` and the DP functions, the layers above
this package, and so cannot live here. Nothing in rlbook imports this module.
"""

if __name__ == "__main__":
    import importlib
    import sys

    sys.exit(importlib.import_module("rlbook.warmup").main())
