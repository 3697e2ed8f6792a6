"""The project's benchmarks, run from the source checkout: ``python -m experiments NAME``.

``python -m experiments --help`` lists them and what each measures; ``python -m
experiments NAME --help`` gives a benchmark's options. They need the ``bench`` extras
(``pip install -e ".[bench]"``). Records of their runs are under ``results/bench/``.
"""
