"""Executes notebooks headless (nbclient), failing on the first cell that raises.

usage: execute.py NOTEBOOK... — each runs with the notebooks folder as its working directory and
is written, executed, to $GLASS_FIGURES/NAME.ipynb (figures land there too).
"""
import os
import sys

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

here = os.path.dirname(os.path.abspath(__file__))
figures = os.environ["GLASS_FIGURES"]
os.makedirs(figures, exist_ok=True)
for path in sys.argv[1:]:
    name = os.path.basename(path)
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=900, kernel_name="python3",
                            resources={"metadata": {"path": here}})
    print(f"executing {name} ...", flush=True)
    try:
        client.execute()
    except CellExecutionError as e:
        nbformat.write(nb, os.path.join(figures, name))
        sys.exit(f"{name}: a cell failed (executed copy in {figures}/{name}):\n{e}")
    nbformat.write(nb, os.path.join(figures, name))
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("name") == "stdout":
                sys.stdout.write("  " + out["text"].replace("\n", "\n  ").rstrip() + "\n")
