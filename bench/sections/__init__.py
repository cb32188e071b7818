"""The README's generated blocks: each module here renders blocks of Markdown from bench/results.json.

A block sits in README.md between ``<!-- bench:NAME:begin ... -->`` and ``<!-- bench:NAME:end -->``.
``bench/readme_table.py`` rewrites every block from results.json and ``tests/core/test_bench_table.py``
checks that the README and the generator agree, so a measured figure in the README cannot drift from
the run that measured it. A module is found by its file name (no registry to edit): it defines
``BLOCKS = {"name": function}``, each function taking the results dict and returning Markdown lines
(without the markers). Figures are looked up with :func:`format.figure`; one missing from the run
raises :class:`format.Missing` and the block says so instead of showing a stale number.
"""
