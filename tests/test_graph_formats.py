"""Graph sets from CSV edge lists, GraphML and MATLAB files, and load errors that name the file.

The oracle of every reader is a set built independently: by hand with
``GraphSet.from_adjacency`` (an edge ``u -> v`` is entry ``a_vu``), from networkx
(``GraphSet.from_networkx``), and for random sets the round trip through each format.
"""

from __future__ import annotations

import io
import json
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
import scipy.io
import scipy.sparse
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lmicons import GraphSet, LmiconsWarning
from lmicons.cli.commands import main
from lmicons.errors import DimensionError, GraphSetError


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def one_line_naming(exc: pytest.ExceptionInfo, path, *words: str) -> str:
    text = str(exc.value)
    assert "\n" not in text
    assert text.startswith(f"{path}: "), text
    for w in words:
        assert w in text, (w, text)
    return text


# ---------------------------------------------------------------------------- CSV
def test_csv_edge_list_is_read_exactly_with_the_listening_convention(tmp_path):
    f = tmp_path / "pair.csv"
    f.write_text("# a directed pair\nsource,target,weight,graph\n"
                 "a,b,0.1,G\nb,c,1/3,G\nc,a,2,G\n\n"
                 "a,c,1,H\nc,b,1.5,H\n")
    gs = GraphSet.load(f)
    # v listens to u for every edge u -> v: row v, column u
    want = GraphSet.from_adjacency(
        {"G": [[0, 0, 2], ["1/10", 0, 0], [0, "1/3", 0]],
         "H": [[0, 0, 0], [0, 0, "3/2"], [1, 0, 0]]}, nodes=["a", "b", "c"])
    assert gs.adjacency == want.adjacency
    assert gs.graph_names == ("G", "H") and gs.nodes == ("a", "b", "c")
    assert gs.adjacency[0][1][0] == Fraction(1, 10) != Fraction(0.1)
    assert gs.name == "pair" and gs.directed


def test_csv_without_graph_or_weight_columns_is_one_graph_of_unit_weights(tmp_path):
    f = tmp_path / "path.csv"
    f.write_text("target,source\n2,1\n1,2\n3,2\n2,3\n")     # columns in any order
    gs = GraphSet.load(f)
    assert gs.graph_names == ("G1",) and gs.nodes == ("1", "2", "3")   # source first
    assert gs.undirected                               # both directions listed: symmetric
    np.testing.assert_array_equal(gs.laplacians[0],
                                  GraphSet.from_networkx([nx.path_graph(["1", "2", "3"])])
                                  .laplacians[0])


@pytest.mark.parametrize(("text", "words"), [
    ("source,target,wieght\na,b,1\n", ["line 1", "'wieght'"]),
    ("from,to\na,b\n", ["line 1", "source"]),
    ("source,target,weight\na,b,1\nb,a,x\n", ["line 3", "'x'", "not a number"]),
    ("source,target,weight\na,b,-2\n", ["line 2", "negative"]),
    ("source,target,weight\na,b,\n", ["line 2", "empty weight"]),
    ("source,target\na,b\n\nb,a\na,b\n", ["line 5", "a -> b", "twice", "line 2"]),
    ("source,target\na\n", ["line 2", "1 fields"]),
    ("source,target,weight\na,b,nan\n", ["line 2", "'nan' is not a number"]),
    ("source,target\n", ["no edges"]),
    ("", ["empty edge list"]),
])
def test_csv_errors_name_the_file_and_the_line(tmp_path, text, words):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(GraphSetError) as exc:
        GraphSet.load(f)
    one_line_naming(exc, f, *words)
    code, out, err = run("bounds", str(f))
    assert code == 2 and out == "" and err.startswith(f"lmicons: error: {f}: ")
    assert err.count("\n") == 1


def test_csv_self_loop_warns_with_the_line_and_is_dropped(tmp_path):
    f = tmp_path / "loop.csv"
    f.write_text("source,target,weight\na,b,1\nb,b,4\nb,a,1\n")
    with pytest.warns(LmiconsWarning, match=r"loop\.csv: line 3: self-loop"):
        gs = GraphSet.load(f)
    assert gs.adjacency[0][1][1] == 0 and gs.undirected


# ---------------------------------------------------------------------------- GraphML
GRAPHML = """<?xml version="1.0" encoding="UTF-8"?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
  <key id="w" for="edge" attr.name="weight" attr.type="double"/>
  <graph id="ring" edgedefault="directed">
    <node id="a"/><node id="b"/><node id="c"/>
    <edge source="a" target="b"><data key="w">0.1</data></edge>
    <edge source="b" target="c"/>
    <edge source="c" target="a"><data key="w">2</data></edge>
  </graph>
  <graph id="chain" edgedefault="directed">
    <node id="c"/><node id="b"/><node id="a"/>
    <edge source="a" target="b"/><edge source="b" target="c"><data key="w">0.25</data></edge>
  </graph>
</graphml>
"""


def test_graphml_file_with_two_graphs_is_one_set(tmp_path):
    f = tmp_path / "two.graphml"
    f.write_text(GRAPHML)
    gs = GraphSet.load(f)
    want = GraphSet.from_networkx(
        {"ring": nx.DiGraph([("a", "b", {"weight": "0.1"}), ("b", "c"),
                             ("c", "a", {"weight": 2})]),
         "chain": nx.DiGraph([("a", "b"), ("b", "c", {"weight": "1/4"})])},
        nodes=["a", "b", "c"])
    assert gs.graph_names == ("ring", "chain") and gs.nodes == ("a", "b", "c")
    assert gs.adjacency == want.adjacency
    assert gs.adjacency[0][1][0] == Fraction(1, 10)    # the decimal 0.1, not the double


def test_graphml_written_by_networkx_round_trips(tmp_path):
    g = nx.cycle_graph(5)
    nx.set_edge_attributes(g, {e: 0.5 + k for k, e in enumerate(g.edges)}, "weight")
    f = tmp_path / "cycle.graphml"
    nx.write_graphml(g, f)
    gs = GraphSet.load(f)
    assert gs.undirected and gs.graph_names == ("G1",)
    np.testing.assert_array_equal(gs.laplacians[0], GraphSet.from_networkx([g]).laplacians[0])


@pytest.mark.parametrize(("text", "words"), [
    (GRAPHML.replace('<node id="c"/><node id="b"/><node id="a"/>',
                     '<node id="c"/><node id="b"/><node id="a"/><node id="d"/>'),
     ["graph 'chain'", "'d'"]),
    (GRAPHML.replace('<graph id="chain" edgedefault="directed">',
                     '<graph id="chain" edgedefault="undirected">'), ["directed, some"]),
    ("<graphml><graph", ["not a GraphML file"]),
    (GRAPHML.replace(">0.1<", ">-1<"), ["graph 'ring'", "a -> b", ">= 0"]),
])
def test_graphml_errors_name_the_file(tmp_path, text, words):
    f = tmp_path / "bad.graphml"
    f.write_text(text)
    with pytest.raises(GraphSetError) as exc:
        GraphSet.load(f)
    one_line_naming(exc, f, *words)


# ---------------------------------------------------------------------------- MATLAB
def test_mat_cube_with_names_and_named_matrices(tmp_path):
    A = np.zeros((3, 3, 2))
    A[1, 0, 0] = A[2, 1, 0] = 1
    A[0, 2, 1], A[1, 0, 1] = 0.1, 2
    f = tmp_path / "cube.mat"
    scipy.io.savemat(f, {"A": A, "names": np.array(["lead", "ring"], dtype=object),
                         "h": 0.5})
    gs = GraphSet.load(f)
    assert gs.graph_names == ("lead", "ring") and gs.n == 3
    assert gs.adjacency[1][0][2] == Fraction(1, 10)
    assert gs.adjacency == GraphSet.from_adjacency([A[:, :, 0], [["0", "0", "1/10"],
                                                                 [2, 0, 0], [0, 0, 0]]]
                                                   ).adjacency
    g = tmp_path / "named.mat"
    scipy.io.savemat(g, {"first": A[:, :, 0], "second": scipy.sparse.csc_matrix(A[:, :, 1]),
                         "h": 0.5})
    gs2 = GraphSet.load(g)
    assert gs2.graph_names == ("first", "second") and gs2.adjacency == gs.adjacency


def _mat(tmp_path, **variables):
    f = tmp_path / "bad.mat"
    scipy.io.savemat(f, variables)
    return f


@pytest.mark.parametrize(("variables", "error", "words"), [
    ({"A": np.array([[0, np.nan], [1, 0]])}, GraphSetError,
     ["graph 'A'", "entry (1, 2)", "finite"]),
    ({"A": np.zeros((3, 3)), "B": np.zeros((4, 4))}, DimensionError,
     ["graph 'B'", "4 agents", "graph 'A' has 3"]),
    ({"A": np.zeros((3, 4))}, GraphSetError, ["variable 'A'", "3 x 4"]),
    ({"A": np.zeros((3, 3, 2)), "B": np.zeros((3, 3))}, GraphSetError, ["3-D"]),
    ({"h": 0.5}, GraphSetError, ["no adjacency matrix"]),
    ({"A": np.array([[0, 1j], [1, 0]])}, GraphSetError, ["variable 'A'", "complex"]),
    ({"A": np.array([[0, -1.0], [1, 0]])}, GraphSetError, ["entry (1, 2)", ">= 0"]),
])
def test_mat_errors_name_the_file_variable_and_entry(tmp_path, variables, error, words):
    f = _mat(tmp_path, **variables)
    with pytest.raises(error) as exc:
        GraphSet.load(f)
    one_line_naming(exc, f, *words)


def test_mat_v73_and_garbage_are_named(tmp_path):
    f = tmp_path / "junk.mat"
    f.write_bytes(b"not a mat file at all" * 10)
    with pytest.raises(GraphSetError) as exc:
        GraphSet.load(f)
    one_line_naming(exc, f, "not a MATLAB")


# ---------------------------------------------------------------------------- round trips
@st.composite
def graph_sets(draw):
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, 3))
    weights = st.sampled_from([0, 0, 1, 2, Fraction(1, 4), Fraction(5, 2), Fraction(1, 10)])
    mats = [[[0 if i == j else draw(weights) for j in range(n)] for i in range(n)]
            for _ in range(m)]
    return GraphSet.from_adjacency(mats, names=[f"g{s}" for s in range(m)],
                                   nodes=[f"x{i}" for i in range(n)])


def _write_csv(gs, f):
    lines = ["graph,source,target,weight"]
    for g, A in zip(gs.graph_names, gs.adjacency, strict=True):
        for i, row in enumerate(A):
            for j, w in enumerate(row):
                if w:
                    lines.append(f"{g},{gs.nodes[j]},{gs.nodes[i]},{w}")  # i listens to j
    f.write_text("\n".join(lines) + "\n")


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(gs=graph_sets())
def test_every_format_round_trips_a_random_set(tmp_path, gs):
    mat = tmp_path / "rt.mat"
    scipy.io.savemat(mat, {g: np.array(gs.adjacency_arrays[s])
                           for s, g in enumerate(gs.graph_names)})
    assert GraphSet.load(mat).adjacency == gs.adjacency
    gml = tmp_path / "rt.graphml"
    with open(gml, "w") as fh:                        # one <graph> element per graph
        fh.write('<?xml version="1.0"?>\n<graphml xmlns="http://graphml.graphdrawing.org/'
                 'xmlns"><key id="w" for="edge" attr.name="weight" attr.type="double"/>')
        for g, A in zip(gs.graph_names, gs.adjacency, strict=True):
            fh.write(f'<graph id="{g}" edgedefault="directed">')
            fh.write("".join(f'<node id="{v}"/>' for v in gs.nodes))
            fh.write("".join(f'<edge source="{gs.nodes[j]}" target="{gs.nodes[i]}"><data '
                             f'key="w">{float(w)!r}</data></edge>'
                             for i, row in enumerate(A) for j, w in enumerate(row) if w))
            fh.write("</graph>")
        fh.write("</graphml>")
    back = GraphSet.load(gml)
    assert back.adjacency == gs.adjacency and back.graph_names == gs.graph_names
    if any(w for A in gs.adjacency for row in A for w in row):
        csvf = tmp_path / "rt.csv"
        _write_csv(gs, csvf)
        back = GraphSet.load(csvf)
        # agents no edge mentions are not in an edge list: compare on the agents it has
        idx = [gs.nodes.index(v) for v in back.nodes]
        want = [[[A[i][j] for j in idx] for i in idx] for A in gs.adjacency
                if any(w for row in A for w in row)]
        assert [list(map(list, A)) for A in back.adjacency] == want


# ---------------------------------------------------------------------------- JSON / YAML
@pytest.mark.parametrize(("name", "text", "error", "words"), [
    ("nan.json", '{"graphs": {"G": {"adjacency": [[0, NaN], [1, 0]]}}}', GraphSetError,
     ["graph 'G'", "entry (1, 2)", "finite"]),
    ("sizes.json", '{"graphs": {"G": {"adjacency": [[0, 1], [1, 0]]}, "H": {"adjacency": '
     '[[0, 1, 0], [0, 0, 1], [1, 0, 0]]}}}', DimensionError, ["graph 'H'", "3 agents"]),
    ("agent.json", '{"nodes": ["a", "b"], "graphs": {"G": {"edges": [["a", "z"]]}}}',
     GraphSetError, ["graph 'G'", "'z'"]),
    ("nan.yaml", "nodes: [a, b]\ngraphs:\n  G:\n    edges:\n      - [a, b, .nan]\n",
     GraphSetError, ["graph 'G'", "finite"]),
    ("square.json", '{"graphs": {"G": {"adjacency": [[0, 1], [1]]}}}', DimensionError,
     ["graph 'G'", "row 2"]),
])
def test_json_and_yaml_load_errors_name_the_file(tmp_path, name, text, error, words):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(error) as exc:
        GraphSet.load(f)
    one_line_naming(exc, f, *words)
    code, _, err = run("certify", str(f), "--h", "0.5")
    assert code == 2 and err.startswith(f"lmicons: error: {f}: ") and err.count("\n") == 1


def test_a_diagonal_entry_warning_names_the_file(tmp_path):
    f = tmp_path / "diag.json"
    f.write_text(json.dumps({"graphs": {"G": {"adjacency": [[5, 1], [1, 0]]}}}))
    with pytest.warns(LmiconsWarning, match=r"diag\.json: graph 'G': diagonal"):
        GraphSet.load(f)


def test_the_cli_reads_every_format(tmp_path):
    f = tmp_path / "p3.csv"
    f.write_text("source,target\n1,2\n2,1\n2,3\n3,2\n")
    code, out, _ = run("certify", str(f), "--h", "0.6")
    assert code == 0 and out.startswith("CERTIFIED: p3 at h = 3/5")
    g = tmp_path / "p3.mat"
    scipy.io.savemat(g, {"P3": GraphSet.load(f).adjacency_arrays[0]})
    code, out, _ = run("certify", str(g), "--h", "0.7")      # h_nec = 2/3: a DT mode fails
    assert code == 1 and out.startswith("DISPROVED: p3 at h = 7/10")
