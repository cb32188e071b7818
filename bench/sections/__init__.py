"""The documents' generated blocks: each module here renders blocks of Markdown from bench/summary.json.

A block sits in README.md or a docs/*.md page between ``<!-- bench:NAME:begin ... -->`` and
``<!-- bench:NAME:end -->`` (or inside a sentence, ``<!-- bench:NAME -->text<!-- /bench:NAME -->``).
``bench/readme_table.py`` rewrites every block and ``tests/core/test_bench_table.py`` checks that the documents
and the generator agree, so a measured figure cannot drift from the run that measured it. A module is found by
its file name (no registry to edit): it defines ``BLOCKS = {"name": function}``, each function taking the
results dict and returning Markdown lines (without the markers), and ``INLINE = {"name": function}`` for
figures inside a sentence. Figures are looked up with :func:`format.figure`; one missing from the run raises
:class:`format.Missing` and the block says so instead of showing a stale number.
"""
