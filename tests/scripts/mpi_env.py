"""The environment for a shapestudy run under mpirun in the script tests.

Open MPI (4.1) loads its components with dlopen and closes them at MPI_Finalize; what they
allocated once and never freed is then reported by LeakSanitizer, in the asan build, with
"<unknown module>" frames that no suppression by library name can match (tests/sanitizers/
lsan.supp), and it fails the run on some runs and not others. Under mpirun the ranks therefore run
without the leak check; the address checks stay on, and the same code outside the MPI hand-out is
leak-checked by the tests that run it without mpirun."""
import os


def mpi_env(env):
    e = dict(env, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    if "ASAN_OPTIONS" in e:
        e["ASAN_OPTIONS"] += ":detect_leaks=0"
    return e
