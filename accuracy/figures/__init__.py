"""Figures and the reproduction report, drawn from results tables only.

Nothing here computes ground truth, shades or renders: each function reads the tables
an experiment wrote (``accuracy.provenance.read_table``) and writes files.

- ``figure1``: the paper's Figure 1 (Phong minus slerp) and its De Moivre companions
- ``torus``:   the paper's Figure 2 (the torus) and the difference images
- ``report``:  ``paper/README.md`` from its template and the tables
"""
