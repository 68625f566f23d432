"""GraphSet: construction, the listening convention, validation, exact file loading."""

from __future__ import annotations

import json
import math
import warnings
from decimal import Decimal
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
from conftest import (
    EXAMPLES,
    LARGE_EXAMPLES,
    graph_set_specs,
    has_spanning_tree_oracle,
    laplacian_exact,
    laplacian_float,
)
from hypothesis import given

import lmicons
from lmicons import (
    DimensionError,
    GraphSet,
    GraphSetError,
    LmiconsError,
    LmiconsWarning,
)


# ---------------------------------------------------------------------------- construction
def test_from_adjacency_basic_shape_names_and_laplacian():
    """from_adjacency keeps sizes, default names/labels, and L = diag(A 1) - A."""
    A = [[0, 1, 0], [2, 0, 1], [0, 0, 0]]
    gs = GraphSet.from_adjacency([A])
    assert (gs.n, gs.m) == (3, 1)
    assert gs.graph_names == ("G1",)
    assert gs.nodes == ("1", "2", "3")
    expected = np.array([[1, -1, 0], [-2, 3, -1], [0, 0, 0]], dtype=float)
    np.testing.assert_array_equal(gs.laplacians[0], expected)
    np.testing.assert_array_equal(gs.laplacians[0] @ np.ones(3), np.zeros(3))
    assert gs.exact_laplacians[0] == tuple(tuple(r) for r in laplacian_exact(A))


def test_from_adjacency_mapping_names_and_labels():
    """A mapping gives the graph names; nodes=... labels the agents."""
    gs = GraphSet.from_adjacency({"up": [[0, 1], [0, 0]], "down": [[0, 0], [1, 0]]},
                                 nodes=["a", "b"], name="pair")
    assert gs.graph_names == ("up", "down")
    assert gs.nodes == ("a", "b")
    assert gs.name == "pair"
    assert gs.adjacency[0][0][1] == 1  # a listens to b in "up"


def test_from_adjacency_keeps_exact_weights():
    """Fractions and "p/q" strings are exact; a numpy float is the binary double it holds."""
    gs = GraphSet.from_adjacency([[[0, "1/3"], [Fraction(2, 7), 0]]])
    assert gs.adjacency[0][0][1] == Fraction(1, 3)
    assert gs.adjacency[0][1][0] == Fraction(2, 7)
    gs = GraphSet.from_adjacency([np.array([[0.0, 0.1], [0.1, 0.0]])])
    assert gs.adjacency[0][0][1] == Fraction(0.1)  # binary double, as documented
    gs = GraphSet.from_adjacency([[[0, Decimal("0.1")], [Decimal("0.1"), 0]]])
    assert gs.adjacency[0][0][1] == Fraction(1, 10)


def test_directed_flag_is_inferred_from_symmetry():
    """directed=None: symmetric matrices make an undirected set, asymmetric a directed one."""
    sym = GraphSet.from_adjacency([[[0, 1], [1, 0]]])
    asym = GraphSet.from_adjacency([[[0, 1], [0, 0]]])
    assert sym.undirected and not sym.directed
    assert not asym.undirected and asym.directed
    declared = GraphSet.from_adjacency([[[0, 2], [2, 0]]], directed=False)
    assert declared.undirected and not declared.directed


def test_networkx_digraph_edge_means_target_listens_to_source():
    """DiGraph edge u -> v (weight w) means v listens to u: a_vu = w, and L matches
    networkx's out-degree Laplacian of the reversed graph."""
    g = nx.DiGraph()
    g.add_nodes_from(["a", "b", "c"])
    g.add_edge("a", "b", weight=2)
    g.add_edge("b", "c", weight=0.5)
    g.add_edge("c", "a")
    gs = GraphSet.from_networkx([g])
    idx = {v: k for k, v in enumerate(gs.nodes)}
    A = gs.adjacency[0]
    assert A[idx["b"]][idx["a"]] == 2
    assert A[idx["c"]][idx["b"]] == Fraction(1, 2)
    assert A[idx["a"]][idx["c"]] == 1
    assert A[idx["a"]][idx["b"]] == 0
    L_nx = nx.laplacian_matrix(g.reverse(), nodelist=["a", "b", "c"]).toarray()
    np.testing.assert_allclose(gs.laplacians[0], L_nx)


def test_networkx_undirected_graph_is_symmetric_and_matches_nx_laplacian():
    """An undirected networkx Graph gives a symmetric A and networkx's Laplacian."""
    g = nx.petersen_graph()
    for k, (u, v) in enumerate(g.edges):
        g.edges[u, v]["weight"] = 1 + (k % 3)
    gs = GraphSet.from_networkx([g, nx.cycle_graph(10)])
    assert gs.undirected and not gs.directed
    A = gs.adjacency_arrays[0]
    np.testing.assert_array_equal(A, A.T)
    np.testing.assert_allclose(gs.laplacians[0],
                               nx.laplacian_matrix(g, nodelist=list(g.nodes)).toarray())
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(gs.laplacians[1])),
                               np.sort(nx.laplacian_spectrum(nx.cycle_graph(10))), atol=1e-12)


def test_networkx_explicit_nodes_allow_missing_isolated_agents():
    """With nodes=..., a graph may omit agents; they are isolated (zero rows/columns)."""
    gs = GraphSet.from_networkx([nx.Graph([(0, 1)])], nodes=[0, 1, 2])
    assert gs.n == 3
    assert gs.adjacency[0][2] == (0, 0, 0)
    assert not gs.spanning_trees()[0].has_spanning_tree


def test_networkx_names_from_mapping():
    """A mapping of networkx graphs names the graphs by its keys."""
    gs = GraphSet.from_networkx({"p": nx.path_graph(3), "c": nx.cycle_graph(3)})
    assert gs.graph_names == ("p", "c")


# ---------------------------------------------------------------------------- validation
def _bad_inputs():
    """(id, callable, error type, fragments the message must contain)."""
    return [
        ("empty", lambda: GraphSet.from_adjacency([]), GraphSetError, ["empty"]),
        ("empty-networkx", lambda: GraphSet.from_networkx([]), GraphSetError, ["empty"]),
        ("non-square", lambda: GraphSet.from_adjacency([[[0, 1, 0], [1, 0, 1]]],
                                                       names=["sq"]),
         DimensionError, ["'sq'", "not square"]),
        ("non-square-numpy", lambda: GraphSet.from_adjacency([np.zeros((2, 3))], names=["np"]),
         DimensionError, ["'np'", "square"]),
        ("one-dimensional", lambda: GraphSet.from_adjacency([np.zeros(3)], names=["v"]),
         DimensionError, ["'v'", "2-D"]),
        ("size-mismatch", lambda: GraphSet.from_adjacency(
            [[[0, 1], [1, 0]], [[0, 1, 0], [1, 0, 1], [0, 1, 0]]], names=["A", "B"]),
         DimensionError, ["'B'", "3 agents", "'A'", "2"]),
        ("negative", lambda: GraphSet.from_adjacency([[[0, -1], [1, 0]]], names=["neg"]),
         GraphSetError, ["'neg'", "(1, 2)", ">= 0"]),
        ("nan", lambda: GraphSet.from_adjacency([[[0, 1], [float("nan"), 0]]], names=["nan"]),
         GraphSetError, ["'nan'", "(2, 1)", "finite"]),
        ("inf", lambda: GraphSet.from_adjacency([np.array([[0, np.inf], [1, 0]])],
                                                names=["inf"]),
         GraphSetError, ["'inf'", "(1, 2)", "finite"]),
        ("minus-inf", lambda: GraphSet.from_adjacency([[[0, 1, 0], [1, 0, -math.inf],
                                                        [0, 1, 0]]], names=["minf"]),
         GraphSetError, ["'minf'", "(2, 3)", "finite"]),
        ("decimal-nan", lambda: GraphSet.from_adjacency([[[0, Decimal("NaN")], [1, 0]]],
                                                        names=["dn"]),
         GraphSetError, ["'dn'", "(1, 2)", "finite"]),
        ("text", lambda: GraphSet.from_adjacency([[[0, "x"], [1, 0]]], names=["txt"]),
         GraphSetError, ["'txt'", "(1, 2)", "not a number"]),
        ("bool", lambda: GraphSet.from_adjacency([[[0, True], [1, 0]]], names=["b"]),
         GraphSetError, ["'b'", "(1, 2)"]),
        ("none", lambda: GraphSet.from_adjacency([[[0, None], [1, 0]]], names=["nn"]),
         GraphSetError, ["'nn'", "(1, 2)"]),
        ("one-agent", lambda: GraphSet.from_adjacency([[[0]]], names=["one"]),
         DimensionError, ["1 agent"]),
        ("asymmetric-undirected", lambda: GraphSet.from_adjacency(
            [[[0, 1, 0], [1, 0, 1], [0, 2, 0]]], names=["asym"], directed=False),
         GraphSetError, ["'asym'", "undirected", "(3, 2)", "(2, 3)"]),
        ("repeated-names", lambda: GraphSet.from_adjacency([[[0, 1], [1, 0]]] * 2,
                                                           names=["G", "G"]),
         GraphSetError, ["unique", "G"]),
        ("names-count", lambda: GraphSet.from_adjacency([[[0, 1], [1, 0]]], names=["a", "b"]),
         GraphSetError, ["2 names", "1 graph"]),
        ("labels-count", lambda: GraphSet.from_adjacency([[[0, 1], [1, 0]]], nodes=["a"]),
         DimensionError, ["1 agent labels", "2 agents"]),
        ("unknown-node", lambda: GraphSet.from_dict(
            {"nodes": ["a", "b"], "graphs": {"G": {"edges": [["a", "b"], ["a", "c"]]}}}),
         GraphSetError, ["'G'", "unknown agent 'c'", "['a', 'c']"]),
        ("edge-twice", lambda: GraphSet.from_dict(
            {"nodes": ["a", "b"], "graphs": {"G": {"edges": [["a", "b"], ["a", "b", 2]]}}}),
         GraphSetError, ["'G'", "listed twice", "['a', 'b', 2]"]),
        ("undirected-edge-twice", lambda: GraphSet.from_dict(
            {"directed": False, "nodes": ["a", "b"],
             "graphs": {"H": {"edges": [["a", "b"], ["b", "a"]]}}}),
         GraphSetError, ["'H'", "listed twice"]),
        ("edge-bad-weight", lambda: GraphSet.from_dict(
            {"nodes": ["a", "b"], "graphs": {"G": {"edges": [["a", "b", -2]]}}}),
         GraphSetError, ["'G'", "['a', 'b', -2]", ">= 0"]),
        ("edges-without-nodes", lambda: GraphSet.from_dict(
            {"graphs": {"G": {"edges": [["a", "b"]]}}}),
         GraphSetError, ["'G'", "nodes"]),
        ("no-graphs", lambda: GraphSet.from_dict({"graphs": {}}), GraphSetError, ["graphs"]),
        ("edges-and-adjacency", lambda: GraphSet.from_dict(
            {"nodes": ["a", "b"],
             "graphs": {"G": {"edges": [], "adjacency": [[0, 1], [1, 0]]}}}),
         GraphSetError, ["'G'", "both"]),
        ("directed-not-bool", lambda: GraphSet.from_dict(
            {"directed": "yes", "graphs": {"G": {"adjacency": [[0, 1], [1, 0]]}}}),
         GraphSetError, ["directed"]),
        ("nx-negative", lambda: GraphSet.from_networkx([nx.Graph([(0, 1, {"weight": -1})])],
                                                       names=["w"]),
         GraphSetError, ["'w'", "(0, 1)", ">= 0"]),
        ("nx-mixed-kinds", lambda: GraphSet.from_networkx([nx.Graph([(0, 1)]),
                                                           nx.DiGraph([(0, 1)])]),
         GraphSetError, ["mix"]),
        ("nx-node-sets", lambda: GraphSet.from_networkx([nx.path_graph(3), nx.path_graph(4)],
                                                        names=["p3", "p4"]),
         GraphSetError, ["'p4'", "agent set"]),
        ("unknown-example", lambda: GraphSet.example("no-such-example"),
         GraphSetError, ["'no-such-example'", "paper-example-1"]),
    ]


@pytest.mark.parametrize(("func", "error", "fragments"),
                         [pytest.param(f, e, m, id=i) for i, f, e, m in _bad_inputs()])
def test_bad_input_raises_typed_error_naming_graph_and_entry(func, error, fragments):
    """Every malformed graph set raises the documented LmiconsError subclass (a ValueError)
    whose message names the graph and the offending entry."""
    with pytest.raises(error) as info:
        func()
    assert isinstance(info.value, LmiconsError)
    assert isinstance(info.value, ValueError)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_diagonal_entries_warn_and_are_dropped():
    """A nonzero diagonal entry warns (LmiconsWarning) naming it, and is dropped: L is the
    same as without it."""
    with pytest.warns(LmiconsWarning, match=r"'loop'.*diagonal entry \(2, 2\)"):
        gs = GraphSet.from_adjacency([[[0, 1, 0], [1, 7, 1], [0, 1, 0]]], names=["loop"])
    assert gs.adjacency[0][1][1] == 0
    np.testing.assert_array_equal(gs.laplacians[0],
                                  laplacian_float([[0, 1, 0], [1, 0, 1], [0, 1, 0]]))


def test_zero_diagonal_does_not_warn():
    """An explicit zero diagonal is silent."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        GraphSet.from_adjacency([[[0, 1], [1, 0]]])


def test_networkx_self_loop_warns_and_is_dropped():
    """A networkx self-loop warns and does not change L."""
    g = nx.DiGraph([(0, 1), (1, 0)])
    g.add_edge(0, 0, weight=3)
    with pytest.warns(LmiconsWarning, match="self-loop"):
        gs = GraphSet.from_networkx([g])
    np.testing.assert_array_equal(gs.laplacians[0], [[1, -1], [-1, 1]])


def test_edge_list_self_loop_warns(tmp_path):
    """A self-loop in a file's edge list warns and is dropped."""
    f = tmp_path / "loop.json"
    f.write_text(json.dumps({"nodes": ["a", "b"],
                             "graphs": {"G": {"edges": [["a", "b"], ["b", "b", 4]]}}}))
    with pytest.warns(LmiconsWarning, match="diagonal"):
        gs = GraphSet.load(f)
    assert gs.adjacency[0][1][1] == 0


# ---------------------------------------------------------------------------- files
def test_json_decimals_are_exact(tmp_path):
    """0.1 in a JSON file is exactly 1/10 (not the binary double); "1/3" and exponents work;
    the file stem names the set when it has no name."""
    f = tmp_path / "weights.json"
    f.write_text('{"directed": true, "nodes": ["a", "b", "c"], "graphs": {'
                 '"G": {"edges": [["a", "b", 0.1], ["b", "c", "1/3"], ["c", "a", 2.5e-1]]},'
                 '"H": {"adjacency": [[0, 0.7, 0], [0, 0, 0], ["3/2", 0, 0]]}}}')
    gs = GraphSet.load(f)
    idx = {v: k for k, v in enumerate(gs.nodes)}
    A, B = gs.adjacency
    assert A[idx["b"]][idx["a"]] == Fraction(1, 10)
    assert A[idx["b"]][idx["a"]] != Fraction(0.1)
    assert A[idx["c"]][idx["b"]] == Fraction(1, 3)
    assert A[idx["a"]][idx["c"]] == Fraction(1, 4)
    assert B[0][1] == Fraction(7, 10)
    assert B[2][0] == Fraction(3, 2)
    assert gs.name == "weights"
    assert gs.graph_names == ("G", "H")


def test_yaml_decimals_are_exact(tmp_path):
    """YAML numbers are exact too: 0.1 is 1/10, "1/3" is 1/3; undirected edges are symmetric."""
    f = tmp_path / "set.yaml"
    f.write_text("name: y\n"
                 "directed: false\n"
                 "nodes: [a, b, c]\n"
                 "graphs:\n"
                 "  G:\n"
                 "    edges:\n"
                 "      - [a, b, 0.1]\n"
                 "      - [b, c, '1/3']\n"
                 "      - [c, a, 1.5e+0]\n")
    gs = GraphSet.load(f)
    A = gs.adjacency[0]
    assert gs.name == "y"
    assert A[0][1] == A[1][0] == Fraction(1, 10)
    assert A[1][2] == A[2][1] == Fraction(1, 3)
    assert A[0][2] == A[2][0] == Fraction(3, 2)
    assert gs.undirected


def test_yaml_nan_weight_is_rejected(tmp_path):
    """A YAML .nan weight raises GraphSetError naming the graph."""
    f = tmp_path / "nan.yml"
    f.write_text("nodes: [a, b]\ngraphs:\n  G:\n    edges:\n      - [a, b, .nan]\n")
    with pytest.raises(GraphSetError, match="'G'.*finite"):
        GraphSet.load(f)


@pytest.mark.parametrize(("suffix", "text", "kind"), [
    (".json", "{not json", "JSON"),
    (".yaml", "graphs: [unclosed", "YAML"),
])
def test_invalid_file_raises_graphseterror_naming_path(tmp_path, suffix, text, kind):
    """A file that does not parse raises GraphSetError naming the path and the format."""
    f = tmp_path / f"broken{suffix}"
    f.write_text(text)
    with pytest.raises(GraphSetError, match=kind) as info:
        GraphSet.load(f)
    assert str(f) in str(info.value)


def test_json_nan_literal_is_rejected(tmp_path):
    """JSON's NaN literal as a weight is rejected (not silently accepted)."""
    f = tmp_path / "nan.json"
    f.write_text('{"graphs": {"G": {"adjacency": [[0, NaN], [1, 0]]}}}')
    with pytest.raises(GraphSetError, match="finite"):
        GraphSet.load(f)


def test_weight_too_large_for_floats_is_rejected_or_usable(tmp_path):
    """A weight beyond the float range either is rejected with GraphSetError or the set can
    be analysed; it must not crash later with an unrelated exception."""
    f = tmp_path / "huge.json"
    f.write_text('{"nodes": ["a", "b", "c"], '
                 '"graphs": {"G": {"edges": [["a", "b", 1e400], ["b", "c"]]}}}')
    try:
        gs = GraphSet.load(f)
    except GraphSetError:
        return
    lmicons.analytic_bounds(gs)


def test_binary_graph_file_raises_graphseterror(tmp_path):
    """A file that is not text raises GraphSetError like any other unparsable file."""
    f = tmp_path / "binary.json"
    f.write_bytes(b"\xff\xfe\x00\x01 not text")
    with pytest.raises(GraphSetError):
        GraphSet.load(f)


def test_to_dict_from_dict_round_trip(tmp_path):
    """to_dict writes exact strings; reading it back gives an equal GraphSet."""
    gs = GraphSet.from_adjacency([[[0, "1/3", 0], [0, 0, Fraction(5, 2)], [1, 0, 0]],
                                  [[0, 1, 1], [1, 0, 0], [1, 0, 0]]],
                                 names=["x", "y"], nodes=["p", "q", "r"], name="rt")
    d = gs.to_dict()
    assert d["graphs"]["x"]["adjacency"][0][1] == "1/3"
    f = tmp_path / "rt.json"
    f.write_text(json.dumps(d))
    back = GraphSet.load(f)
    assert back == gs
    assert GraphSet.from_dict(d) == gs


# ---------------------------------------------------------------------------- spanning trees
def test_spanning_tree_reports_for_examples(example):
    """two-leaders' G2 has no spanning tree (groups {1} and {4}); the chain is rooted at 1."""
    rep = example("two-leaders").spanning_trees()
    assert rep[0].has_spanning_tree and rep[0].roots == ("1",)
    assert not rep[1].has_spanning_tree
    assert set(rep[1].closed_groups) == {("1",), ("4",)}
    assert not example("two-leaders").has_spanning_trees
    ring = example("directed-ring-6").spanning_trees()[0]
    assert ring.has_spanning_tree and set(ring.roots) == set("123456")


@given(graph_set_specs(min_n=2, max_n=7, max_m=2, trees=None))
def test_spanning_trees_agree_with_networkx_reachability(spec):
    """has_spanning_tree matches brute-force reachability; every reported root reaches all
    agents, and every agent that reaches all is reported as a root."""
    gs = spec.graph_set()
    for A, rep in zip(spec.mats, gs.spanning_trees(), strict=True):
        assert rep.has_spanning_tree == has_spanning_tree_oracle(A)
        n = len(A)
        g = nx.DiGraph()
        g.add_nodes_from(range(n))
        g.add_edges_from((j, i) for i in range(n) for j in range(n) if A[i][j] > 0)
        reach_all = {gs.nodes[r] for r in range(n) if len(nx.descendants(g, r)) == n - 1}
        if rep.has_spanning_tree:
            assert set(rep.roots) == reach_all
        else:
            assert len(rep.closed_groups) >= 2
            assert not reach_all


@given(graph_set_specs(min_n=2, max_n=6, max_m=2, trees=None))
def test_laplacians_match_independent_construction(spec):
    """Float and exact Laplacians equal diag(A 1) - A computed independently; rows sum to 0."""
    gs = spec.graph_set()
    for A, L, Lq in zip(spec.mats, gs.laplacians, gs.exact_laplacians, strict=True):
        assert Lq == tuple(tuple(r) for r in laplacian_exact(A))
        np.testing.assert_allclose(L, laplacian_float(A))
        assert all(sum(row) == 0 for row in Lq)


# ---------------------------------------------------------------------------- examples
def test_example_names_lists_all_builtins():
    """example_names() lists exactly the documented built-in examples."""
    assert sorted(lmicons.example_names()) == sorted(EXAMPLES + LARGE_EXAMPLES)


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_example_loads_and_is_described(name):
    """Each example loads, is named after its file, has >= 2 agents and a description."""
    gs = GraphSet.example(name)
    assert gs.name == name
    assert gs.n >= 2 and gs.m >= 1
    assert gs.description


def test_example_structures(example):
    """Structural facts of the examples, checked with numpy spectra."""
    p3 = example("path-3")
    np.testing.assert_allclose(np.linalg.eigvalsh(p3.laplacians[0]), [0, 1, 3], atol=1e-12)
    star = example("star-5")
    np.testing.assert_allclose(np.linalg.eigvalsh(star.laplacians[0]), [0, 1, 1, 1, 5],
                               atol=1e-12)
    assert example("paper-example-2").undirected and example("paper-example-2").m == 3
    assert example("directed-switching-pair").m == 2
    chain = np.array(example("leader-chain-4").laplacians[0])
    assert np.allclose(chain, np.tril(chain))  # triangular: eigenvalues on the diagonal
    np.testing.assert_array_equal(np.diag(chain), [0, 1, 1, 1])


def test_str_mentions_kind_and_size(example):
    """str(GraphSet) states the kind, the graphs and the agents."""
    s = str(example("paper-example-2"))
    assert "undirected" in s and "6 agents" in s and "a, b, c" in s
