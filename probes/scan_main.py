"""The public-API scan (probes/apitable.py) on the current fit: tol alone, band weights alone, operator rows alone,
and operator rows with tol 0.005 and band weights."""
import sys, itertools
sys.argv = sys.argv[:1]
import os
sys.path.insert(0, os.path.dirname(__file__))
import apitable as a

tp = a.table_plus()
a.run("table, default", a.src)
a.run("table, tol .005 mp40", a.src, tol=0.005, max_poles=40)
a.run("table, tol .0025 mp40", a.src, tol=0.0025, max_poles=40)
for W, sig in ((30, 0.03), (100, 0.03), (300, 0.03)):
    a.run(f"table, tol .01 W{W} s{sig}", a.src, weights=a.band(W, sig))
a.run("table+op, default", tp)
a.run("table+op, tol .005 mp40", tp, tol=0.005, max_poles=40)
for W, sig in itertools.product((30, 100, 300), (0.02, 0.03, 0.04)):
    a.run(f"table+op tol .005 mp40 W{W} s{sig}", tp, tol=0.005, max_poles=40, weights=a.band(W, sig))
