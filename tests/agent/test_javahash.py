"""Jason's hash codes and java.util.HashSet's iteration order, against values from a real JVM.

The expected values were printed by OpenJDK 17 (String.hashCode, and the iteration order of a
HashSet of keys with chosen hash codes), so these tests pin our model of Java to Java itself.
"""

from __future__ import annotations

from agent.javahash import JavaHashOrder, java_set_order, literal_hash, string_hash
from agent.parser import parse_literal
from agent.terms import Literal


def test_string_hash_is_javas():
    assert string_hash("default") == 1544803905
    assert string_hash("tick") == 3559837
    assert string_hash("facingWall") == 591222980
    assert string_hash("bumperPressed") == 694203967
    assert string_hash("ä€x") == 478512  # UTF-16 code units, not bytes


def _int32(x: int) -> int:
    return (x + (1 << 31)) % (1 << 32) - (1 << 31)


def test_literal_hash_follows_jasons_structure_formula():
    # Atom: functor + namespace ("default"); Structure: 7 * h + hash(arg); number: 37 * (int) v
    atom = string_hash("bumperPressed") + string_hash("default")
    assert literal_hash(parse_literal("bumperPressed")) == _int32(atom) == -2055959424
    base = string_hash("tick") + string_hash("default")
    assert literal_hash(parse_literal("tick(148)")) == _int32(base * 7 + 37 * 148)
    # numbers hash by their integer part, so these two literals collide, as in Jason
    a, b = parse_literal("f(0.487,0.15)"), parse_literal("f(0.3,-0.4)")
    assert literal_hash(a) == literal_hash(b)
    assert literal_hash(parse_literal("~p")) == literal_hash(parse_literal("p")) + 3271


def _keys(hashes):
    keys = []
    for i, h in enumerate(hashes):
        lit = Literal(f"k{i}")
        lit.jhash = h
        keys.append(lit)
    return keys


def test_fresh_set_order_matches_java():
    # java: new HashSet<>() of keys with these hash codes, added in this order, iterates as below
    cases = [
        ([0x85748C80 - (1 << 32), 0x5E8A00F8], ["k1", "k0"]),
        ([17, 1, 33, 49, 2, 65536, -5, 0x7FFFFFFF],
         ["k7", "k0", "k1", "k2", "k3", "k5", "k4", "k6"]),
        ([3 + 16 * i for i in range(13)],  # the 13th key grows the table to 32 buckets
         [f"k{i}" for i in range(0, 13, 2)] + [f"k{i}" for i in range(1, 13, 2)]),
    ]
    for hashes, expected in cases:
        keys = _keys(hashes)
        assert [k.functor for k in java_set_order(keys, len(keys))] == expected


def test_incremental_set_keeps_its_capacity_like_java():
    # java: add 13 keys (table grows to 32), remove 12, add two more: iteration [k12, y, x]
    order = JavaHashOrder()
    keys = _keys([i * 16 + 1 for i in range(13)])
    for k in keys:
        order.add(k.functor, k)
    for k in keys[:12]:
        order.discard(k.functor)
    x, y = _keys([17 + 32, 2])
    order.add("x", x)
    order.add("y", y)
    assert order.ordered() == ["k12", "y", "x"]
