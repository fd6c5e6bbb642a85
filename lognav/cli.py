"""The ``lognav`` command.

Sub-commands::

    lognav paper                      every notebook and benchmark -> paper_results/, then whether it reproduced
    lognav bench NAME                 a benchmark -> paper_results/bench/NAME.json (`lognav bench -h` lists them)
    lognav scene generate SEED OUT    a procedural house as scene JSON (+ --mesh FILE.glb|.ply)
    lognav scene procthor FILE OUT    import a ProcTHOR house JSON as a lognav scene
    lognav episodes SCENE TASK N OUT  sample a seeded episode set (SCENE: a scene JSON)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .errors import LognavError


def _bench(args) -> int:
    from .bench import BENCHMARKS

    name = "query_tune" if args.name == "query" and args.split == "tune" else args.name
    if name not in BENCHMARKS:
        print(f"unknown benchmark {args.name!r}; available: {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    spec = BENCHMARKS[name]
    overrides = {}
    if args.frames:
        if name != "render":
            print("--frames applies to the render benchmark only", file=sys.stderr)
            return 2
        overrides["n_frames"] = args.frames
    if args.split and spec.module != "lognav.bench.query":
        print("--split applies to the query benchmark only", file=sys.stderr)
        return 2
    if args.houses:
        if spec.module != "lognav.bench.query":
            print("--houses applies to the query benchmark only", file=sys.stderr)
            return 2
        from .bench.query import TUNE_HOUSES
        from .seeds import DEFAULT_EVAL_HOUSES

        overrides["houses"] = list(TUNE_HOUSES if name == "query_tune" else DEFAULT_EVAL_HOUSES)[: args.houses]
    figures = spec.run(args.out_dir, quick=args.quick, **overrides)
    flat = {k: v for k, v in figures.items() if not isinstance(v, (dict, list))}
    width = max(len(k) for k in flat)
    for key, value in flat.items():
        print(f"{key:<{width}}  {value}")
    print(f"-> {Path(args.out_dir) / spec.output_name}")
    return 0


def _scene_generate(args) -> int:
    from .scenes.mesh_io import export_mesh
    from .scenes.procedural import generate_house

    scene = generate_house(args.seed, n_rooms=args.rooms)
    scene.save(args.out)
    if args.mesh:
        export_mesh(scene, args.mesh)
    print(f"{scene.name}: {len(scene.rooms)} rooms, {scene.floor_area:.0f} m^2, {len(scene.objects)} objects -> {args.out}")
    return 0


def _scene_procthor(args) -> int:
    from .scenes.procthor import load_procthor

    scene = load_procthor(args.file)
    scene.save(args.out)
    print(f"{scene.name}: {len(scene.rooms)} rooms, {len(scene.doors)} doors, {len(scene.objects)} objects -> {args.out}")
    return 0


def _episodes(args) -> int:
    from .eval.episodes import make_episodes
    from .scenes.model import Scene

    scene = Scene.load(args.scene)
    episodes = make_episodes(scene, args.task, args.n, args.seed)
    episodes.save(args.out)
    print(f"{len(episodes)} {args.task} episodes in {scene.name} -> {args.out}")
    return 0


def _paper(args) -> int:
    from .paper import run_paper

    t0 = time.perf_counter()
    result = run_paper(out_dir=args.out_dir, quick=args.quick, force=args.force)
    print(f"paper results in {args.out_dir} ({time.perf_counter() - t0:.0f} s)")
    for name, status in result["summary"].items():
        print(f"  {name}: {status}")
    report = result["reproduction"]
    for row in report["figures"]:
        if row["verdict"] not in ("same",):
            print(f"  {row['step']}: {row['figure']}: committed {row['committed']}, this run {row['this_run']}: "
                  f"{row['verdict']}")
    if report["figures"]:
        print(f"reproduction: {report['verdict']} ({report['n_same']} same, {report['n_within_tolerance']} within "
              f"tolerance, {report['n_not_reproduced']} not reproduced, {report['n_timings']} timings not judged) "
              f"-> {Path(args.out_dir) / 'reproduction.md'}")
    else:
        print(f"reproduction: {report['verdict']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lognav", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("paper", help="regenerate paper_results/ headless")
    p.add_argument("--out-dir", default="paper_results")
    p.add_argument("--quick", action="store_true", help="small parameters (a smoke run)")
    p.add_argument("--force", action="store_true", help="rerun every step, even those whose content key is unchanged")
    p.set_defaults(func=_paper)

    from .bench import BENCHMARKS

    p = sub.add_parser("bench", help="run a benchmark", formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="benchmarks (each writes paper_results/bench/NAME.json):\n" + "\n".join(
                           f"  {spec.name:<13} {spec.summary}" for spec in BENCHMARKS.values()))
    p.add_argument("name", help=f"one of: {', '.join(BENCHMARKS)}")
    p.add_argument("--quick", action="store_true", help="the benchmark's small parameters (a smoke run)")
    p.add_argument("--out-dir", default="paper_results/bench")
    p.add_argument("--frames", type=int, default=None, help="frames per measurement (render)")
    p.add_argument("--houses", type=int, default=None, help="use the first N houses of the split (query)")
    p.add_argument("--split", choices=["eval", "tune"], default=None,
                   help="query: evaluation houses (query.json) or tuning houses, which choose the not-found threshold (query_tune.json)")
    p.set_defaults(func=_bench)

    scene = sub.add_parser("scene", help="make or import scenes").add_subparsers(dest="scene_command", required=True)
    p = scene.add_parser("generate", help="a procedural house")
    p.add_argument("seed", type=int)
    p.add_argument("out")
    p.add_argument("--rooms", type=int, default=None)
    p.add_argument("--mesh", default=None, help="also export a labelled mesh (.glb or .ply)")
    p.set_defaults(func=_scene_generate)
    p = scene.add_parser("procthor", help="import a ProcTHOR house JSON")
    p.add_argument("file")
    p.add_argument("out")
    p.set_defaults(func=_scene_procthor)

    p = sub.add_parser("episodes", help="sample an episode set")
    p.add_argument("scene", help="a lognav scene JSON")
    p.add_argument("task", choices=["objectnav", "instancenav_text", "instancenav_image"])
    p.add_argument("n", type=int)
    p.add_argument("out")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_episodes)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (LognavError, FileNotFoundError) as exc:
        print(f"lognav: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
