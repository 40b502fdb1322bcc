"""Import a script of bench/ as a module (bench/ is not a package), for the probes' tests."""
import importlib.util
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / 'bench'


def load_bench(name: str):
    """bench/<name>.py as the module `name` (registered in sys.modules)."""
    spec = importlib.util.spec_from_file_location(name, BENCH / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
