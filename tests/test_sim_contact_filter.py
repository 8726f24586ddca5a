"""The native contact filter (runtime/sim/contact_filter.py) skips only pairs that cannot touch:
it never drops a pair MuJoCo makes a contact of, it does skip the bore facets the peg is
clear of, and a step with it gives the same bits as a step without it."""
import ctypes

import mujoco
import pytest

from runtime.sim import contact_filter

if not contact_filter.install():
    pytest.skip("the filter is not in (TAL_CONTACT_FILTER=0, or no C compiler or MuJoCo headers here): "
                "MuJoCo's own filter runs", allow_module_level=True)

FILTER = contact_filter._state["fn"]


def _skips(m, d, g1, g2) -> bool:
    return bool(FILTER(ctypes.c_void_p(m._address), ctypes.c_void_p(d._address), g1, g2))


@pytest.fixture(scope="module")
def peg_in_bore():
    """A bench trial of PEG3 into BLOCKS_SIDE4 (reduced scene) stopped 10 mm down the bore."""
    from runtime.bench import SimTrialFactory, _sim_cell, draw_trials, run_one
    from runtime.control.params import InsertParams
    params = InsertParams(obj="PEG3", peg_side="PEG3_SIDE1", depth_mm=10.0, mx_th_nm=0.015, my_th_nm=0.015,
                          fx_th_n=2.07, fy_th_n=2.07, timeout_s=60.0, speed_mm_s=5.0)
    factory = SimTrialFactory(reduced=True)
    assert run_one(factory, params, "thesis", draw_trials(2, seed=5)[1]).ok
    return _sim_cell(factory)[0]


def _bore(sim):
    m = sim.model
    return [g for g in range(m.ngeom) if "_bore" in (m.geom(g).name or "")]


def test_every_pair_in_contact_passes_the_filter(peg_in_bore):
    sim = peg_in_bore
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    assert d.ncon > 0
    for c in d.contact[:d.ncon]:
        assert not _skips(m, d, int(c.geom[0]), int(c.geom[1]))


def test_the_facets_the_peg_is_clear_of_are_skipped_and_the_touched_ones_not(peg_in_bore):
    sim = peg_in_bore
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    peg = sim.sim_object("PEG3").geoms[0]
    touched = {int(g) for c in d.contact[:d.ncon] for g in c.geom}
    bore = _bore(sim)
    assert touched & set(bore)
    skipped = [g for g in bore if _skips(m, d, peg, g)]
    assert not touched & set(skipped)
    assert len(skipped) >= len(bore) // 2          # the far side of the bore is well clear


def test_a_step_with_the_filter_gives_the_same_bits_as_without(peg_in_bore):
    sim = peg_in_bore
    m = sim.model
    start = mujoco.MjData(m)
    mujoco.mj_copyData(start, m, sim.data)
    runs = []
    for fn in (None, FILTER):
        mujoco.set_mjcb_contactfilter(fn)
        d = mujoco.MjData(m)
        mujoco.mj_copyData(d, m, start)
        for _ in range(50):
            mujoco.mj_step(m, d)
        runs.append((d.qpos.copy(), d.qvel.copy(), d.sensordata.copy(), d.ncon))
    mujoco.set_mjcb_contactfilter(FILTER)
    (q0, v0, s0, n0), (q1, v1, s1, n1) = runs
    assert n0 == n1 > 0
    assert q0.tobytes() == q1.tobytes() and v0.tobytes() == v1.tobytes() and s0.tobytes() == s1.tobytes()


def test_the_filter_keeps_mujocos_own_contype_test():
    m = mujoco.MjModel.from_xml_string("""<mujoco><worldbody>
      <geom name="a" type="box" size="0.1 0.1 0.1" contype="1" conaffinity="1"/>
      <body><freejoint/><geom name="b" type="box" size="0.1 0.1 0.1" pos="0 0 0.15" contype="2" conaffinity="2"/></body>
      <body><freejoint/><geom name="c" type="cylinder" size="0.05 0.1" pos="0 0 0.15" contype="1" conaffinity="1"/></body>
      <body><freejoint/><geom name="far" type="cylinder" size="0.05 0.1" pos="0 0 0.5" contype="1" conaffinity="1"/></body>
    </worldbody></mujoco>""")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    a, b, c, far = (m.geom(n).id for n in ("a", "b", "c", "far"))
    assert _skips(m, d, a, b)                   # contype/conaffinity say no
    assert not _skips(m, d, a, c)               # overlapping
    assert _skips(m, d, a, far)                 # 0.3 m clear of the box's top face
