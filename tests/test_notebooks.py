"""Every lecture notebook runs top to bottom headless (nbclient + ipykernel)."""

import os
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat", reason="notebooks need the test extra (nbformat, nbclient, ipykernel)")
nbclient = pytest.importorskip("nbclient")

ROOT = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
NOTEBOOKS = sorted(ROOT.glob("Lec0*/notebook.ipynb"))


def test_one_notebook_per_lecture():
    assert len(NOTEBOOKS) == 5


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.parent.name for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    env = dict(os.environ, MPLBACKEND="Agg")
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    os.environ.update(env)
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    html = "".join(str(o.get("data", {}).get("text/html", "")) for o in outputs)
    assert "<img" in html or "animation" in html.lower()  # the quadrotor animation rendered
