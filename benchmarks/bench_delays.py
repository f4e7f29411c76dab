"""Benchmark: the coupled preset's linearisation with its delays exact (issue #24 item 6),
best of ``--repeat``, beside ``--busy N`` busy processes of its own.

* ``--what frd``: a 1000-point frequency response -- the exact-delay ``DelayStateSpace`` (8
  states and the line's two delays), the package's exact ``frequency_response``, and
  python-control's FRD of the Padé-8 model (24 states), what a user would take instead.
* ``--what time``: a 5 s throttle step response at 512 Hz -- ``delays.step_response`` of the
  exact model, ``ct.forced_response`` of the Padé-8 model on the same grid, and a method of
  steps on ``scipy.integrate.solve_ivp`` (LSODA, one solve per delay interval, the delayed
  signals from the previous intervals' dense output: PR #1148's way) at the tolerance that
  first reaches the exact response's accuracy, both measured against the exact response at
  τ/512.
* ``--what roots`` (issue #25 item 4): the exact characteristic roots of the preset's
  linearisation (``poles()`` and ``is_stable()``) beside the eigenvalues of its Padé-8 and
  Padé-20 models (24 and 48 states, what a user would take instead), the six rightmost
  compared; and the exact root locus of a bleed-valve P gain on p_2 over 200 gains beside
  the Padé-8 closed loop's eigenvalues at the same gains.

Run by hand:  python benchmarks/bench_delays.py [--what frd|time|roots|all] [--busy 2]
[--repeat 5]
"""

import argparse
import dataclasses

import control as ct
import numpy as np
from bench_startup import busy
from scipy.integrate import solve_ivp
from timing import best_of

from compressor_control import Actuator, IECValve
from compressor_control import surge_control as sc
from compressor_control.delays import step_response
from compressor_control.rigs import van_helvoirt_2007


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--what", choices=["frd", "time", "roots", "all"], default="all")
    parser.add_argument("--busy", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rig = van_helvoirt_2007(pipeline=True)
    op = rig.equilibrium(15723.0, 0.5)
    exact, pade = rig.linearize(op, delay="exact"), rig.linearize(op, pade_order=8)
    with busy(args.busy):
        if args.what in ("frd", "all"):
            frequency_domain(rig, op, exact, pade, args)
        if args.what in ("time", "all"):
            time_domain(exact, pade, args)
        if args.what in ("roots", "all"):
            roots(rig, op, exact, args)
            locus(args)


def frequency_domain(rig, op, exact, pade, args):
    omega = np.logspace(-1, 2.5, 1000)
    ours, frd = best_of(lambda: exact.frequency_response(omega), args.repeat)
    package, reference = best_of(lambda: rig.frequency_response(op, omega), args.repeat)
    peer, _ = best_of(lambda: ct.frd(pade, omega), args.repeat)
    apart = np.max(np.abs(frd.frdata - reference.frdata)) / np.max(np.abs(reference.frdata))
    print(f"1000-point FRD beside {args.busy} busy processes, best of {args.repeat}:")
    print(f"  DelayStateSpace ({exact.nstates} states, {exact.tau.size} delays), exact: "
          f"{1e3 * ours:.1f} ms")
    print(f"  rig.frequency_response, exact: {1e3 * package:.1f} ms ({apart:.1e} apart)")
    print(f"  ct.frd of the Padé-8 model ({pade.nstates} states): {1e3 * peer:.1f} ms")


def time_domain(exact, pade, args):
    t = np.arange(0.0, 5.0 + 1e-9, 1.0 / 512)
    u = exact.input_labels.index("throttle_opening")
    reference = step_response(exact, t, input=u, max_step=exact.tau.min() / 512).outputs[:, 0]
    scale = np.max(np.abs(reference))

    def error(y):
        return np.max(np.abs(y - reference)) / scale

    ours, r = best_of(lambda: step_response(exact, t, input=u), args.repeat)
    U = np.zeros((pade.ninputs, t.size))
    U[pade.input_labels.index("throttle_opening")] = 1.0
    peer, p = best_of(lambda: ct.forced_response(pade, t, U), args.repeat)
    print(f"5 s step response at 512 Hz beside {args.busy} busy processes, best of "
          f"{args.repeat} (error: max |y - exact at τ/512| / max |y|):")
    print(f"  delays.step_response, exact ({exact.nstates} states): {1e3 * ours:.1f} ms, "
          f"error {error(r.outputs[:, 0]):.1e}")
    print(f"  ct.forced_response of the Padé-8 model ({pade.nstates} states): "
          f"{1e3 * peer:.1f} ms, error {error(p.outputs):.1e} (the Padé delays' own)")
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
        lsoda, y = best_of(lambda rtol=rtol: method_of_steps(exact, t, u, rtol), 1)
        if error(y) <= error(r.outputs[:, 0]) or rtol == 1e-11:
            break
    print(f"  method of steps on solve_ivp(LSODA), rtol = atol·1e3 = {rtol:.0e}: "
          f"{1e3 * lsoda:.0f} ms, error {error(y):.1e} ({lsoda / ours:.0f}x the exact one)")


def method_of_steps(sys, t, u, rtol):
    """The peer: x' = A x + B1 e_u + B2 z(t - tau), z = C2 x + D21 e_u (retarded: D22 = 0),
    one LSODA solve per interval of length min(tau), zero past."""
    P, nu, ny = sys.P, sys.ninputs, sys.noutputs
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    B1, B2, C1, C2 = B[:, u], B[:, nu:], C[:ny], C[ny:]
    D11, D12, D21 = D[:ny, u], D[:ny, nu:], D[ny:, u]
    assert not np.any(D[ny:, nu:]), "the peer takes retarded systems only"
    tau, pieces = sys.tau, []

    def z(s):
        for t0, t1, sol in reversed(pieces):
            if s >= t0:
                return C2 @ sol(min(s, t1)) + D21
        return np.zeros(tau.size)

    def delayed(s):
        return np.array([z(s - tk)[k] for k, tk in enumerate(tau)])

    x, t0, step = np.zeros(A.shape[0]), 0.0, tau.min()
    while t0 < t[-1]:
        t1 = min(t0 + step, t[-1])
        sol = solve_ivp(lambda s, x: A @ x + B1 + B2 @ delayed(s), (t0, t1), x,
                        method="LSODA", rtol=rtol, atol=rtol * 1e-3, dense_output=True).sol
        pieces.append((t0, t1, sol))
        x, t0 = sol(t1), t1
    states = np.array([next(sol for a, b, sol in pieces if a <= s <= b)(s) for s in t]).T
    w = np.array([delayed(s) for s in t]).T
    return (C1 @ states + D12 @ w + D11[:, None])


def roots(rig, op, exact, args):
    ours, found = best_of(exact.poles, args.repeat)
    verdict, stable = best_of(exact.is_stable, args.repeat)
    print(f"characteristic roots beside {args.busy} busy processes, best of {args.repeat}:")
    print(f"  DelayStateSpace.poles() ({exact.nstates} states, {exact.tau.size} delays): "
          f"{1e3 * ours:.0f} ms, {found.size} roots; is_stable(): {1e3 * verdict:.0f} ms "
          f"({stable})")
    for order in (8, 20):
        model = rig.linearize(op, pade_order=order)
        peer, eig = best_of(lambda model=model: np.linalg.eigvals(model.A), args.repeat)
        apart = max(np.min(np.abs(eig - s)) / abs(s) for s in found[:6])
        print(f"  eigenvalues of the Padé-{order} model ({model.nstates} states): "
              f"{1e3 * peer:.1f} ms, six rightmost {apart:.1e} from the exact roots")


def locus(args):
    rig = dataclasses.replace(van_helvoirt_2007(pipeline=True),
                              bleed_valve=IECValve(kv=300.0, x_t=0.7, temperature=302.6),
                              actuators={"bleed_opening": Actuator(time_constant=0.02)})
    op = rig.equilibrium(15723.0, 0.30, bleed_opening=0.1)
    gains = np.concatenate([[0.0], np.geomspace(1e-6, 1e-2, 199)])
    kwargs = {"actuator": "bleed_opening", "measurement": "p_2", "gains": gains}
    ours, exact = best_of(lambda: sc.root_locus(rig, op, **kwargs), args.repeat)
    peer, pade = best_of(lambda: sc.root_locus(rig, op, delay="pade", **kwargs),
                         args.repeat)
    print(f"200-gain root locus (bleed P gain on p_2, throttle 0.30) beside {args.busy} busy "
          f"processes, best of {args.repeat}:")
    print(f"  exact characteristic roots, traced: {ours:.2f} s ({exact.loci.shape[1]} loci)")
    print(f"  eigenvalues of the Padé-8 closed loop ({pade.loci.shape[1]} loci): {peer:.2f} s")


if __name__ == "__main__":
    main()
