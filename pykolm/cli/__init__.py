"""The cli layer: the ``pykolm`` command line (main), what its sub-commands
share (common) and the sub-commands kept apart for their imports
(shear_command, sweep_commands, fit_command). It may import every layer below.

The attribute ``pykolm.cli.main`` is the entry-point function (the console
script and ``python -m pykolm``), which shadows the module of that name; the
module is ``importlib.import_module("pykolm.cli.main")``."""
from .main import main
