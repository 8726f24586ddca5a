"""The net of the assembly station for a compiled program (thesis ch. 6, Fig 6.2).

Fig 6.2 survives only as its caption, so the net is rebuilt from the text of
ch. 6 and §2.2–2.4; each place and transition cites the sentence behind it.
The shape, per task of the program (one subnet each, in program order):

    SCHED ─accept─▶ ASMBUSY ─(REQ)─▶ feed ─▶ convey ─▶ sense ─▶ locate ─(GNT)─▶ track&grasp
          ─▶ OBJFAIL? ─▶ orient ─▶ mate | MATFAIL by TOUT | MATFAIL before TOUT ─▶ retract ─▶ next task

The resources are places: the arm (ASMFREE), the conveyor's free slots
(BELT_FREE, its capacity) and the vision system (VISION_FREE).  After the last
task the product is unloaded and the next one begins, so the net is closed and
cyclic: a dead marking is a real deadlock.  `cyclic=False` leaves out the
unloading: the single-product run, whose intended terminal marking is named
`product_done`.

Departure from the thesis, on purpose: ch. 6 lets the mating race TOUT.  Here
the outcome of a mating is a weighted immediate choice with the measured
frequencies, then the time of that outcome (a successful insertion's time, TOUT
for a timeout, the time of an earlier failure).  A race of an exponential
mating against TOUT would make MATFAIL e^(-TOUT/mean) ≈ 1e-6 where benches
measure far more; the mixture reproduces the measured outcome and its time.
"""
from __future__ import annotations

from runtime.gspn.net import Distribution, Net
from runtime.gspn.params import Param, TaskShape

# The sentences behind the net (thesis ch. 6 and §2.2), quoted where they are used.
Q_ACCEPT = ("§6: \"After accepting an assignment as specified by the current task level instruction, the "
            "assembling processor issues the REQ(OBJNAME) signal\"")
Q_ASMFREE = "§6: \"ASMFREE, which indicates that the assembling processor is free to accept a task from the task scheduler.\""
Q_ASMBUSY = ("§6: \"ASMBUSY, which indicates that the assembling processor is currently busy executing an assembly "
             "task and is not able to accept a new task.\"")
Q_SCHED = "§6: \"The ROBSTATE communication line insures the synchronization between the task scheduler and assembling processor.\""
Q_FEED = "§2.2: \"During the acquisition phase, an object, previously specified, is fed onto the conveyor belt.\""
Q_BELT = "§2.2: \"In conjunction with a conveyor, a vision system is used to provide a flexible part presentation system.\""
Q_SENSE = "§2.2: \"A presence sensor detects the object and triggers both the vision system and the position sensor.\""
Q_LOCATE = ("§6: \"using its positional sensors will provide the absolute position, POSOBJ, of this object. This "
            "positional information is transmitted to the assembling processor as the parameter of the GNT(POSOBJ) "
            "granting signal.\"")
Q_GRASP = ("§6: \"Upon receiving this signal, the assembling processor will be able to grasp the object\"; "
           "\"Tracking and grasping and mating are considered herein as being stochastically timed transitions.\"")
Q_OBJFAIL = ("§6: \"If the object arrives at the end of the conveyor and the robot fails to grasp it, the ROBSTATE "
             "communication line is then set to OBJFAIL indicating this failure to the TASK SCHEDULER.\"")
Q_RESCHED = "§6: \"Being aware of this situation the task scheduler will reschedul the task.\""
Q_ORIENT = ("§6: \"After grasping the object, the assembling processor will carry out the \"orientation & relative "
            "positioning\" and the \"mating\" phases of the assembly task.\"")
Q_MATE = "§6: \"Tracking and grasping and mating are considered herein as being stochastically timed transitions.\""
Q_TOUT = ("§6: \"If the object mating does not succeed in the time allotted, TOUT, this is also considered a failure "
          "and ROBSTATE is set to the MATFAIL value.\"; deterministically timed (\"cross-hatched box\")")
Q_MATFAIL = "§6: \"MATFAIL, which indicates that the assembling processor failed to mate the object within a given amount of time, TOUT.\""
Q_OTHERFAIL = ("§6: \"OBJFAIL, which indicates that the assembling processor has failed in carrying out an assembly "
               "task.\" — a mating that stops before TOUT (jam, lost hole) ends MATFAIL in the executor")
Q_RETRACT = "Fig 2.4 / the plan: release, retract; the task ends and ROBSTATE returns to ASMFREE"
Q_PUTAWAY = "the plan of a removal (RMV_LOC_PIN, RMV_TEMP_SUP) puts the part on the conveyor, which carries it off"
Q_UNLOAD = ("closed cyclic net (issue 13): the finished product is unloaded and a fresh base part set up by a timed "
            "cell operation, and the next product begins")
Q_VISION = "§2.2: \"The vision system and the position sensor provide the absolute position of the object.\""


def build_station(shapes: list[TaskShape], params: dict[str, Param], belt_capacity: int = 1,
                  cyclic: bool = True, name: str = "station") -> Net:
    if not shapes:
        raise ValueError("the program has no tasks: there is no station to model")
    net = Net(name)
    net.place("ASMFREE", 1, Q_ASMFREE, "resource")
    net.place("BELT_FREE", belt_capacity, Q_BELT + " (free places on the belt: its capacity)", "resource")
    net.place("VISION_FREE", 1, Q_VISION, "resource")
    n = len(shapes)
    for k, s in enumerate(shapes):
        net.place(f"SCHED_{s.line}", 1 if k == 0 else 0, Q_SCHED + f" — task of line {s.line} is next", f"task:{s.line}")
    net.place("PRODUCT_DONE", 0, "the last task has ended ASMFREE: the product is assembled", "station")

    def dist(key: str) -> Distribution:
        return params[key].dist

    for k, s in enumerate(shapes):
        L, g = f"L{s.line}", f"task:{s.line}"
        nxt = f"SCHED_{shapes[k + 1].line}" if k + 1 < n else "PRODUCT_DONE"
        busy = net.place(f"ASMBUSY_{L}", 0, Q_ASMBUSY, g)
        if s.presented:
            req = net.place(f"REQ_{L}", 0, Q_ACCEPT + f" — REQ({s.obj})", g)
            net.immediate(f"accept_{L}", {f"SCHED_{s.line}": 1, "ASMFREE": 1}, {busy: 1, req: 1}, cite=Q_ACCEPT, group=g)
            onbelt = net.place(f"ONBELT_{L}", 0, Q_FEED, g)
            net.timed(f"feed_{L}", {req: 1, "BELT_FREE": 1}, {onbelt: 1}, dist("feed"), Q_FEED, g, "feed")
            atend = net.place(f"ATEND_{L}", 0, "§6: \"the object present at the end of the conveyor belt\"", g)
            net.timed(f"convey_{L}", {onbelt: 1}, {atend: 1}, dist("convey"), Q_BELT, g, "convey")
            locating = net.place(f"LOCATING_{L}", 0, Q_SENSE, g)
            net.immediate(f"sense_{L}", {atend: 1, "VISION_FREE": 1}, {locating: 1}, cite=Q_SENSE, group=g)
            gnt = net.place(f"GNT_{L}", 0, Q_LOCATE + f" — GNT(POSOBJ of {s.obj})", g)
            net.timed(f"locate_{L}", {locating: 1}, {gnt: 1, "VISION_FREE": 1}, dist("locate"), Q_LOCATE, g, "locate")
            tried = net.place(f"GRASPED_{L}", 0, Q_GRASP + " — the gripper has closed", g)
            net.timed(f"track_grasp_{L}", {gnt: 1, busy: 1}, {tried: 1}, dist(f"{L}.grasp"), Q_GRASP, g, f"{L}.grasp")
            held = net.place(f"HELD_{L}", 0, Q_ORIENT + " — the part is held", g)
            p_obj = params[f"{L}.p_objfail"].probability
            net.immediate(f"grasp_ok_{L}", {tried: 1}, {held: 1, "BELT_FREE": 1}, weight=1.0 - p_obj,
                          cite=Q_GRASP + " — the part leaves the belt", group=g, param=f"{L}.p_objfail")
            if p_obj > 0:
                objfail = net.place(f"OBJFAIL_{L}", 0, Q_OBJFAIL, g)
                net.immediate(f"objfail_{L}", {tried: 1}, {objfail: 1, "BELT_FREE": 1}, weight=p_obj,
                              cite=Q_OBJFAIL + " — the part falls off the end of the belt", group=g,
                              param=f"{L}.p_objfail")
                net.immediate(f"resched_obj_{L}", {objfail: 1}, {f"SCHED_{s.line}": 1, "ASMFREE": 1},
                              cite=Q_RESCHED, group=g)
        else:
            net.immediate(f"accept_{L}", {f"SCHED_{s.line}": 1, "ASMFREE": 1}, {busy: 1},
                          cite=Q_ACCEPT.split(", the assembling")[0] + "\" (the part is in the assembly: no REQ)", group=g)
            held = net.place(f"HELD_{L}", 0, "the part in the assembly is grasped", g)
            net.timed(f"grasp_{L}", {busy: 1}, {held: 1}, dist(f"{L}.grasp"), "the plan: approach and grasp a part "
                      "of the assembly", g, f"{L}.grasp")
        positioned = net.place(f"POSITIONED_{L}", 0, Q_ORIENT + " — oriented and positioned", g)
        net.timed(f"orient_{L}", {held: 1}, {positioned: 1}, dist(f"{L}.orient"), Q_ORIENT, g, f"{L}.orient")
        mated = net.place(f"MATED_{L}", 0, "the task's relation holds (the plan's MATED)", g)
        if f"{L}.mate" in params:
            mating = net.place(f"MATING_{L}", 0, Q_MATE + " — the mating that succeeds", g)
            if s.mating:
                p_to, p_other = params[f"{L}.p_timeout"].probability, params[f"{L}.p_otherfail"].probability
                if p_to + p_other < 1.0:      # else no mating ever succeeds: liveness will say so
                    net.immediate(f"mate_start_{L}", {positioned: 1}, {mating: 1}, weight=1.0 - p_to - p_other,
                                  cite=Q_MATE + " — the mating will succeed (measured frequency)", group=g,
                                  param=f"{L}.p_timeout")
                matfail = None
                if p_to > 0 or p_other > 0:
                    matfail = net.place(f"MATFAIL_{L}", 0, Q_MATFAIL, g)
                    net.immediate(f"resched_mat_{L}", {matfail: 1}, {f"SCHED_{s.line}": 1, "ASMFREE": 1},
                                  cite=Q_RESCHED + " (MATFAIL: the part is put aside, a fresh one requested)", group=g)
                if p_to > 0:
                    slow = net.place(f"TOUT_RUNNING_{L}", 0, Q_TOUT + " — the mating that will not finish", g)
                    net.immediate(f"mate_slow_{L}", {positioned: 1}, {slow: 1}, weight=p_to,
                                  cite=Q_TOUT + " (measured frequency of MATFAIL by TOUT)", group=g,
                                  param=f"{L}.p_timeout")
                    net.timed(f"TOUT_{L}", {slow: 1}, {matfail: 1}, dist(f"{L}.tout"), Q_TOUT, g, f"{L}.tout")
                if p_other > 0:
                    bad = net.place(f"FAILING_{L}", 0, Q_OTHERFAIL, g)
                    net.immediate(f"mate_bad_{L}", {positioned: 1}, {bad: 1}, weight=p_other,
                                  cite=Q_OTHERFAIL + " (measured frequency)", group=g, param=f"{L}.p_otherfail")
                    net.timed(f"fail_{L}", {bad: 1}, {matfail: 1}, dist(f"{L}.fail_time"), Q_OTHERFAIL, g,
                              f"{L}.fail_time")
            else:
                net.immediate(f"mate_start_{L}", {positioned: 1}, {mating: 1}, cite=Q_MATE, group=g)
            net.timed(f"mate_{L}", {mating: 1}, {mated: 1}, dist(f"{L}.mate"), Q_MATE, g, f"{L}.mate")
        else:
            net.immediate(f"place_{L}", {positioned: 1}, {mated: 1}, cite="the plan: the part is placed (no force mating)",
                          group=g)
        retracting = net.place(f"RETRACTING_{L}", 0, Q_RETRACT, g)
        if s.removes:
            away = net.place(f"ONBELT_OUT_{L}", 0, Q_PUTAWAY, g)
            net.immediate(f"put_away_{L}", {mated: 1, "BELT_FREE": 1}, {retracting: 1, away: 1}, cite=Q_PUTAWAY, group=g)
            net.timed(f"carry_off_{L}", {away: 1}, {"BELT_FREE": 1}, dist("carry_off"), Q_PUTAWAY, g, "carry_off")
        else:
            net.immediate(f"release_{L}", {mated: 1}, {retracting: 1}, cite=Q_RETRACT, group=g)
        net.timed(f"retract_{L}", {retracting: 1}, {nxt: 1, "ASMFREE": 1}, dist(f"{L}.retract"), Q_RETRACT, g,
                  f"{L}.retract")
    if cyclic:
        net.timed("unload", {"PRODUCT_DONE": 1}, {f"SCHED_{shapes[0].line}": 1}, dist("unload"), Q_UNLOAD, "station",
                  "unload")
    # the intended end of a single-product run: product assembled, every resource back
    net.terminal["product_done"] = {"PRODUCT_DONE": 1, "ASMFREE": 1, "BELT_FREE": belt_capacity, "VISION_FREE": 1}
    return net
