"""The ``vbi`` command line: :mod:`vbi_ros.cli.main` is the entry point."""

from vbi_ros.blas import single_threaded_blas_by_default

# Before any submodule imports numpy (see vbi_ros.blas).
single_threaded_blas_by_default()
