"""``hoverlab realitygap``: Lab 1, the exported Crazyflie LQR gain on realistic vehicles, and a retune."""

from __future__ import annotations

from ._common import dump_json

HELP = "Lab 1's reality gap: the exported LQR gain on realistic Crazyflies (lag, latency, PWM, battery, noise, mass)"


def add_arguments(p):
    p.add_argument("--seed", type=int, default=0, help="seed of the randomized vehicles (default %(default)s)")
    p.add_argument("--vehicles", type=int, default=8, help="realistic vehicles per evaluation (default %(default)s)")
    p.add_argument("--T", type=float, default=4.0, help="flight time, s (default %(default)s)")
    p.add_argument("--plot", default=None, help="write the figure (PNG) here")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args) -> int:
    from .._validate import HoverlabError
    from ..studies import RealityGapConfig, reality_gap

    if args.vehicles < 1:
        raise HoverlabError(f"--vehicles must be a whole number >= 1, got {args.vehicles}", "--vehicles")
    if not args.T > 0:
        raise HoverlabError(f"--T must be a duration > 0 s, got {args.T}", "--T")
    res = reality_gap(args.seed, RealityGapConfig(vehicles=args.vehicles, T=args.T))
    doc = res.as_dict()
    if args.plot:
        doc["figure"] = str(res.figure(args.plot))
    if args.json:
        print(dump_json(doc))
        return 0
    print(f"exported LQR gain, cost integral(e'Qe + du'R du) dt over {args.T:g} s:")
    print(f"  nominal model      {res.nominal_cost:8.3g}   RMS position {1e3 * res.nominal_rms_m:6.0f} mm")
    print(f"  realistic vehicles {res.realistic_cost:8.3g}   RMS position {1e3 * res.realistic_rms_m:6.0f} mm"
          f"   (x{res.degradation:.2f})")
    print(f"  retuned (R x {res.retune['R_scale']:g}, position maxima x {res.retune['position_scale']:g}) "
          f"{res.retuned_cost:8.3g}   RMS position {1e3 * res.retuned_rms_m:6.0f} mm   "
          f"({100 * res.recovered_share:.0f} % of the loss won back, fresh vehicles)")
    if args.plot:
        print(f"wrote {doc['figure']}")
    return 0
