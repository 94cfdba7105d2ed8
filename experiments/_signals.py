"""Imported first by every Hydra entry point of ``experiments/``, before NumPy starts its
threads: run as a script, the entry point blocks ``SIGTERM``/``SIGINT``/``SIGHUP`` and handles
them in one watcher thread (``assemblycomplete.cli.signals``), as the command line does. A
multirun's driver stopped by one of them kills its joblib/loky workers (they hold no state
worth a graceful end), records the jobs in progress ``interrupted`` in the run store
(``assemblycomplete.pipeline.tracking.interrupt_active``), prints one line and exits with
128 + the signal number (143, 130, 129). Imported as a module (the tests, a loky worker
re-importing the script as ``__mp_main__``) it does nothing.
"""

import os
import sys

_main = sys.modules.get("__main__")
_script = getattr(_main, "__file__", None)
if (getattr(_main, "__name__", None) == "__main__" and _script
        and os.path.dirname(os.path.abspath(_script)) == os.path.dirname(os.path.abspath(__file__))):
    from assemblycomplete.cli.signals import install_signal_watcher

    install_signal_watcher(message="worker processes stopped, the jobs in progress recorded interrupted")
