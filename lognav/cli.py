"""The ``lognav`` command.

Sub-commands::

    lognav paper                      run every notebook headless and the benchmarks -> paper_results/
    lognav bench NAME                 a benchmark -> paper_results/bench/NAME.json  (NAME: render)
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

BENCHMARKS = {
    "render": "lognav.bench.render",
    "topology": "lognav.bench.topology",
    "mapping": "lognav.bench.mapping",
    "query": "lognav.bench.query",
    "encoders": "lognav.bench.encoders",
    "exploration": "lognav.bench.exploration",
    "field_tuning": "lognav.bench.field_tuning",
}


def _bench(args) -> int:
    import importlib

    if args.name not in BENCHMARKS:
        print(f"unknown benchmark {args.name!r}; available: {', '.join(sorted(BENCHMARKS))}", file=sys.stderr)
        return 2
    module = importlib.import_module(BENCHMARKS[args.name])
    kwargs = {"out_dir": args.out_dir}
    if args.frames:
        if args.name != "render":
            print("--frames applies to the render benchmark only", file=sys.stderr)
            return 2
        kwargs["n_frames"] = args.frames
    if args.split:
        if args.name != "query":
            print("--split applies to the query benchmark only", file=sys.stderr)
            return 2
        kwargs["split"] = args.split
    if args.houses:
        if args.name != "query":
            print("--houses applies to the query benchmark only", file=sys.stderr)
            return 2
        from .bench.query import TUNE_HOUSES
        from .seeds import DEFAULT_EVAL_HOUSES

        kwargs["houses"] = list(TUNE_HOUSES if args.split == "tune" else DEFAULT_EVAL_HOUSES)[: args.houses]
    figures = module.run(**kwargs)
    flat = {k: v for k, v in figures.items() if not isinstance(v, (dict, list))}
    width = max(len(k) for k in flat)
    for key, value in flat.items():
        print(f"{key:<{width}}  {value}")
    name = args.name + ("_tune" if getattr(args, "split", None) == "tune" else "")
    print(f"-> {Path(args.out_dir) / (name + '.json')}")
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
    summary = run_paper(out_dir=args.out_dir, quick=args.quick)
    print(f"paper results in {args.out_dir} ({time.perf_counter() - t0:.0f} s)")
    for name, status in summary.items():
        print(f"  {name}: {status}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lognav", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("paper", help="regenerate paper_results/ headless")
    p.add_argument("--out-dir", default="paper_results")
    p.add_argument("--quick", action="store_true", help="small parameters (a smoke run)")
    p.set_defaults(func=_paper)

    p = sub.add_parser("bench", help="run a benchmark")
    p.add_argument("name", help=f"one of: {', '.join(sorted(BENCHMARKS))}")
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
