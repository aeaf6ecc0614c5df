"""LAMMPS reference runs of the SPH cases that `vv export` writes.

    reference/lammps/.venv/bin/python reference/lammps/sph_lammps.py DIR [--level LABEL] [--bench]

DIR holds `problem.json` and one `particles-<label>.csv` per level. For each
level (or only LABEL) the script writes a LAMMPS data file of exactly those
particles and an input script into `DIR/work/<label>/`, runs LAMMPS's SPH
package on them with the exported time step and step count, dumps the fluid
at the level's output steps and reduces the dumps to what `vv` compares:

- sph-poiseuille: the velocity profile across the channel, the mean
  streamwise velocity in rows one spacing wide centred on the rows of the
  exported fluid;
- sph-dam-break: the surge front, the largest streamwise coordinate of the
  fluid particles within two spacings of the floor.

It writes `DIR/results.json` (the reductions and LAMMPS's timings per level;
with --level, only that level) and `DIR/PROVENANCE.toml`.

With --bench --level LABEL it runs that level for its `bench_steps` (else
its `steps`) with no dumps in `DIR/work/<label>-bench/`, writes nothing
else into DIR, and prints as its last line one JSON object of timings and
peak memory. --ranks N runs such a bench on N MPI ranks instead of the
reference runs' two (`vv bench` also times both codes on one core each).

The LAMMPS model, and where it differs from `vv`'s:

- kernel: Lucy's quartic, whose support is LAMMPS's `h`; it is given the
  exported support (2h, the cubic spline's support in `vv`);
- equation of state: Tait with gamma = 7 and B = c0^2 rho0 / 7, no
  background pressure;
- viscosity: Morris et al. (1997) laminar viscosity (`sph/taitwater/morris`,
  dynamic viscosity mu) or Monaghan's (1992) artificial viscosity
  (`sph/taitwater`, alpha as exported, but with LAMMPS's h = our 2h in
  mu_ij: about twice the dissipation of the same alpha with our h);
  LAMMPS has no style with both;
- density: the continuity equation from the exported initial densities,
  with no density diffusion;
- integrator: `fix sph`, velocity Verlet with half-step density updates
  and a forward-extrapolated velocity in the viscous terms;
- walls: `fix sph/stationary` particles, which keep zero velocity and
  evolve their density by continuity like the fluid (Tait pressure from
  it); they get no velocity or pressure extrapolated from the fluid.
"""

import argparse
import csv
import datetime
import importlib.metadata
import json
import math
import os
import platform
import re
import resource
import shlex
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
VENV = HERE / ".venv"
INSTALLED_WITH = ('python3 -m venv reference/lammps/.venv && '
                  'reference/lammps/.venv/bin/pip install "lammps[mpi]"')

# The reference machine has two cores: one MPI rank on each.
MPI_RANKS = 2
KINDS = ("sph-poiseuille", "sph-dam-break")
CSV_HEADER = ["x", "y", "z", "vx", "vy", "vz", "density", "mass", "wall"]
FLUID_TYPE, WALL_TYPE = 1, 2
# LAMMPS's Tait equation of state has the exponent 7 built in.
TAIT_EXPONENT = 7.0
# Steps between the log's thermodynamic lines.
THERMO_EVERY = 500
# Steps between checks of the ranks' particle counts (rebalanced past 5 %).
BALANCE_EVERY = 100
LOOP_LINE = re.compile(
    r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)
LOG_TAIL_LINES = 40
# LAMMPS's arguments, run in a level's work folder.
LMP_ARGUMENTS = ["-in", "in.lmp", "-log", "log.lammps"]
KERNEL = "Lucy kernel with support h_LAMMPS = our 2h; ours is the cubic spline with support 2h"
INTEGRATOR = "fix sph: velocity Verlet, half-step density updates, extrapolated velocity"
WALLS = "fix sph/stationary: zero velocity, continuity density, nothing extrapolated from the fluid"


def fail(message):
    """Stops with `message` on stderr and exit status 1."""
    raise SystemExit(message)


def relative(path):
    """`path` relative to the repository root where it lies inside it: the
    provenance names no machine's directories."""
    path = Path(path).absolute()
    try:
        return str(path.relative_to(REPO))
    except ValueError:
        return str(path)


def require(mapping, keys, where):
    """The values of `keys` in the JSON object `mapping`, or a failure
    naming `where` and the first missing key."""
    if not isinstance(mapping, dict):
        fail(f"{where}: expected a JSON object")
    missing = [k for k in keys if k not in mapping]
    if missing:
        fail(f"{where}: missing {missing[0]!r}")
    return [mapping[k] for k in keys]


def load_problem(directory):
    """`problem.json` of an export, checked for what this script uses."""
    path = directory / "problem.json"
    try:
        problem = json.loads(path.read_text())
    except FileNotFoundError:
        fail(f"{path}: no such file (write it with `vv export`)")
    except json.JSONDecodeError as err:
        fail(f"{path}: not valid JSON: {err}")
    kind, dimension, fluid, _, domain, reduce, levels = require(
        problem, ["kind", "dimension", "fluid", "body_force", "domain", "reduce", "levels"],
        str(path))
    require(problem, ["case"], str(path))
    if kind not in KINDS:
        fail(f"{path}: kind {kind!r} is not one of {', '.join(KINDS)}")
    if dimension != 2:
        fail(f"{path}: dimension {dimension}; this script runs the 2-D cases only")
    fluid_keys = ["density", "sound_speed", "viscosity", "artificial_viscosity", "tait_exponent"]
    for key, value in zip(fluid_keys, require(fluid, fluid_keys, f"{path}: fluid")):
        if not is_number(value) or value < 0:
            fail(f"{path}: fluid.{key} must be a non-negative number")
    if not (isinstance(problem["body_force"], list) and len(problem["body_force"]) == 3
            and all(is_number(b) for b in problem["body_force"])):
        fail(f"{path}: body_force must be a list of three numbers")
    if fluid["tait_exponent"] != TAIT_EXPONENT:
        fail(f"{path}: fluid.tait_exponent {fluid['tait_exponent']}; "
             f"LAMMPS's Tait equation has {TAIT_EXPONENT:g}")
    if fluid["viscosity"] > 0 and fluid["artificial_viscosity"] > 0:
        fail(f"{path}: both fluid.viscosity and fluid.artificial_viscosity are set; "
             "LAMMPS's SPH pair styles carry one or the other")
    origin, lengths, periodic = require(domain, ["origin", "lengths", "periodic"],
                                        f"{path}: domain")
    if not (all(isinstance(v, list) and len(v) == 3 for v in (origin, lengths, periodic))
            and all(is_number(v) for v in origin + lengths)
            and all(isinstance(v, bool) for v in periodic)):
        fail(f"{path}: domain.origin and .lengths must be three numbers, .periodic three booleans")
    if kind == "sph-poiseuille":
        require(reduce, ["profile"], f"{path}: reduce")
        axes = require(reduce["profile"], ["axis", "component"], f"{path}: reduce.profile")
    else:
        require(reduce, ["front"], f"{path}: reduce")
        axis, floor = require(reduce["front"], ["axis", "floor"], f"{path}: reduce.front")
        if not is_number(floor):
            fail(f"{path}: reduce.front.floor must be a number")
        axes = [axis]
    if any(axis not in (0, 1) or isinstance(axis, bool) for axis in axes):
        fail(f"{path}: reduce: an axis or component must be 0 or 1 in 2-D")
    if not isinstance(levels, list) or not levels:
        fail(f"{path}: levels must be a non-empty list")
    for i, level in enumerate(levels):
        where = f"{path}: levels[{i}]"
        require(level, ["label", "spacing", "support", "skin", "time_step", "steps",
                        "output_steps", "particles", "fluid_particles", "wall_particles"], where)
        for key in ("spacing", "support", "skin", "time_step"):
            if not is_number(level[key]) or level[key] <= 0:
                fail(f"{where}.{key} must be a positive number")
        steps = level["steps"]
        for key in ("steps", "bench_steps"):
            if key in level and not (is_integer(level[key]) and level[key] > 0):
                fail(f"{where}.{key} must be a positive integer")
        outputs = level["output_steps"]
        if not (isinstance(outputs, list) and outputs
                and all(is_integer(s) and 1 <= s <= steps for s in outputs)):
            fail(f"{where}.output_steps must be a non-empty list of steps in 1..{steps}")
    return problem


def is_number(value):
    """Whether a JSON value is a finite number (not a boolean)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def is_integer(value):
    """Whether a JSON value is an integer (not a boolean)."""
    return isinstance(value, int) and not isinstance(value, bool)


def read_particles(path, level, domain):
    """The particles of one level as (x, y, z, vx, vy, vz, density, mass,
    wall) tuples, checked against the level's counts and the domain."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        fail(f"{path}: no such file (named by problem.json)")
    if not rows or rows[0] != CSV_HEADER:
        fail(f"{path}: first line must be {','.join(CSV_HEADER)}")
    particles = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(CSV_HEADER):
            fail(f"{path}:{number}: {len(row)} fields, expected {len(CSV_HEADER)}")
        try:
            values = [float(v) for v in row[:8]]
            wall = int(row[8])
        except ValueError:
            fail(f"{path}:{number}: not a number")
        if wall not in (0, 1):
            fail(f"{path}:{number}: wall must be 0 or 1, found {wall}")
        if not all(math.isfinite(v) for v in values) or values[6] <= 0 or values[7] <= 0:
            fail(f"{path}:{number}: density and mass must be positive and every value finite")
        particles.append((*values, wall))
    walls = sum(p[8] for p in particles)
    if (len(particles) - walls, walls) != (level["fluid_particles"], level["wall_particles"]):
        fail(f"{path}: {len(particles) - walls} fluid and {walls} wall particles, "
             f"problem.json says {level['fluid_particles']} and {level['wall_particles']}")
    for axis in range(2):
        if domain["periodic"][axis]:
            lo = domain["origin"][axis]
            hi = lo + domain["lengths"][axis]
            if any(not lo <= p[axis] < hi for p in particles):
                fail(f"{path}: a particle lies outside the periodic domain "
                     f"[{lo}, {hi}) along axis {axis}")
    return particles


def type_masses(particles, path):
    """The mass of the fluid and of the wall particles. LAMMPS's SPH pair
    styles read the per-type mass, so each kind must have one mass."""
    masses = {}
    for wall in (0, 1):
        values = [p[7] for p in particles if p[8] == wall]
        if values and max(values) - min(values) > 1e-12 * max(values):
            fail(f"{path}: the {('fluid', 'wall')[wall]} particles' masses differ "
                 f"({min(values)} to {max(values)}); LAMMPS's SPH styles need one mass per type")
        masses[wall] = values[0] if values else None
    # With no wall particles type 2 is empty, but LAMMPS wants its mass set.
    return masses[0], (masses[1] if masses[1] is not None else masses[0])


def box(particles, domain, level):
    """LAMMPS box bounds and boundary letters. Periodic axes are the
    domain's; the others span the domain and every particle with a
    cutoff's margin and are shrink-wrapped with that minimum (`m`), so a
    particle that escapes the tank is not lost but seen. 2-D LAMMPS wants
    z periodic and straddling z = 0; its thickness (one spacing here)
    enters no SPH quantity."""
    bounds, letters = [], []
    for axis in range(2):
        lo = domain["origin"][axis]
        hi = lo + domain["lengths"][axis]
        if domain["periodic"][axis]:
            letters.append("p")
        else:
            margin = level["support"]
            lo = min(lo, min(p[axis] for p in particles)) - margin
            hi = max(hi, max(p[axis] for p in particles)) + margin
            letters.append("m")
        bounds.append((lo, hi))
    bounds.append((-0.5 * level["spacing"], 0.5 * level["spacing"]))
    letters.append("p")
    return bounds, " ".join(letters)


def write_data(path, particles, bounds, masses):
    """A LAMMPS data file for atom_style sph: per atom its type, density,
    internal energy (zero), heat capacity (one, unused) and position, and
    its velocity. Type 1 is fluid, type 2 wall. In 2-D LAMMPS normalises
    its kernel over the plane, so the exported mass per unit depth
    (rho0 spacing^2) with the exported densities is consistent as it is."""
    lines = [f"LAMMPS data file: {len(particles)} SPH particles from vv export", "",
             f"{len(particles)} atoms", "2 atom types", ""]
    for (lo, hi), name in zip(bounds, "xyz"):
        lines.append(f"{lo!r} {hi!r} {name}lo {name}hi")
    lines += ["", "Masses", "", f"{FLUID_TYPE} {masses[0]!r}", f"{WALL_TYPE} {masses[1]!r}",
              "", "Atoms # sph", ""]
    for i, p in enumerate(particles, start=1):
        kind = WALL_TYPE if p[8] else FLUID_TYPE
        lines.append(f"{i} {kind} {p[6]!r} 0.0 1.0 {p[0]!r} {p[1]!r} {p[2]!r}")
    lines += ["", "Velocities", ""]
    for i, p in enumerate(particles, start=1):
        lines.append(f"{i} {p[3]!r} {p[4]!r} {p[5]!r}")
    path.write_text("\n".join(lines) + "\n")


def next_dump_variable(output_steps, steps):
    """An equal-style LAMMPS expression for the dump's next step after the
    current one: the next output step, and past the last one a step the
    run never reaches."""
    terms, previous = [], 0
    for s in sorted(set(output_steps)):
        terms.append(f"(step>={previous})*(step<{s})*{s}")
        previous = s
    terms.append(f"(step>={previous})*{steps + 1}")
    return "+".join(terms)


def pair_commands(problem, level):
    """The pair style and coefficients for the fluid's viscosity model:
    Morris's viscosity with the dynamic viscosity, or else Monaghan's
    artificial viscosity with alpha. LAMMPS writes Monaghan's
    mu_ij = h v_ij.r_ij / (r_ij^2 + 0.01 h^2) with its cutoff (our 2h)
    where Monaghan (1992) has the smoothing length, so the same alpha
    dissipates about twice as much as with our h."""
    fluid = problem["fluid"]
    if fluid["viscosity"] > 0:
        style, coefficient = "sph/taitwater/morris", fluid["viscosity"]
    else:
        style, coefficient = "sph/taitwater", fluid["artificial_viscosity"]
    return [f"pair_style      {style}",
            f"pair_coeff      * * {fluid['density']!r} {fluid['sound_speed']!r} "
            f"{coefficient!r} {level['support']!r}"]


def write_input(path, problem, level, steps, boundary, dumps):
    """The LAMMPS input script of one level; `dumps` switches the fluid
    snapshots at the output steps on."""
    force = problem["body_force"][:2]
    magnitude = math.hypot(*force)
    # The exported Verlet skin, vv's own: lists are rebuilt whenever a
    # particle has moved half of it, so it sets cost, not accuracy.
    skin = level["skin"]
    lines = [
        f"# {problem['case']}, level {level['label']}: written by sph_lammps.py",
        "units           si",
        "dimension       2",
        "atom_style      sph",
        f"boundary        {boundary}",
        "newton          on",
        "read_data       data.lmp",
        f"group           fluid type {FLUID_TYPE}",
        f"group           wall type {WALL_TYPE}",
        *pair_commands(problem, level),
        f"neighbor        {skin!r} bin",
        # Wall-wall pairs change nothing (both have zero velocity and the
        # walls' forces are never integrated), so they are not listed.
        f"neigh_modify    every 1 delay 0 check yes exclude type {WALL_TYPE} {WALL_TYPE}",
        "fix             integrate fluid sph",
        "fix             walls wall sph/stationary",
    ]
    if magnitude > 0:
        lines.append(f"fix             body fluid gravity {magnitude!r} vector "
                     f"{force[0] / magnitude!r} {force[1] / magnitude!r} 0.0")
    lines += [
        "fix             plane all enforce2d",
        # The dam break's fluid starts in one corner of the tank: without
        # rebalancing, one of the two ranks would hold nearly all of it.
        f"fix             balance all balance {BALANCE_EVERY} 1.05 shift xy 20 1.01",
        f"timestep        {level['time_step']!r}",
        "thermo_style    custom step time ke",
        f"thermo          {THERMO_EVERY}",
        # The log is written as far as the last thermodynamic line even when
        # another rank aborts the run.
        "thermo_modify   flush yes",
    ]
    if dumps:
        lines += [
            f"variable        next equal {next_dump_variable(level['output_steps'], steps)}",
            "dump            fluid fluid custom 1 dump.*.txt id x y vx vy",
            "dump_modify     fluid every v_next sort id format float %.17g",
        ]
    lines.append(f"run             {steps}")
    path.write_text("\n".join(lines) + "\n")


def run_lammps(work, ranks):
    """Runs `in.lmp` in `work` on `ranks` MPI ranks; returns (total wall
    time of mpirun, loop time, log text). A failed run prints the tail of
    LAMMPS's log and stops."""
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        p for p in (str(VENV / "lib"), env.get("LD_LIBRARY_PATH", "")) if p)
    env["OMP_NUM_THREADS"] = "1"
    command = [str(VENV / "bin" / "mpirun"), "-np", str(ranks), str(VENV / "bin" / "lmp"),
               *LMP_ARGUMENTS]
    start = time.perf_counter()
    try:
        done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True)
    except FileNotFoundError:
        fail(f"{command[0]}: not found; install LAMMPS with: {INSTALLED_WITH}")
    total = time.perf_counter() - start
    log_path = work / "log.lammps"
    log = log_path.read_text() if log_path.exists() else ""
    loop = LOOP_LINE.search(log)
    if done.returncode != 0 or loop is None:
        tail = log.splitlines()[-LOG_TAIL_LINES:]
        # Only rank 0 writes the log; another rank's error reaches the screen.
        others = [line for line in (done.stdout + done.stderr).splitlines()
                  if ("ERROR" in line or "Abort" in line) and line not in tail]
        fail("\n".join([f"LAMMPS failed in {work} (exit status {done.returncode}); "
                        "the end of its log:", *tail, *others]))
    return total, float(loop.group(1)), log


def read_dump(path):
    """The atoms of one `dump custom` snapshot as {column: [values]}."""
    lines = path.read_text().splitlines()
    start = lines.index("ITEM: NUMBER OF ATOMS")
    count = int(lines[start + 1])
    header = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    columns = lines[header].split()[2:]
    rows = [line.split() for line in lines[header + 1:header + 1 + count]]
    return {name: [float(r[i]) for r in rows] for i, name in enumerate(columns)}


def snapshots(work, level):
    """(step, time, snapshot) at each output step of a level's run."""
    result = []
    for step in sorted(set(level["output_steps"])):
        path = work / f"dump.{step}.txt"
        if not path.exists():
            fail(f"{path}: LAMMPS wrote no snapshot at step {step}")
        result.append((step, step * level["time_step"], read_dump(path)))
    return result


def velocity_profile(snapshot, rows, level, reduce, step):
    """The mean of the velocity component over each initial row of fluid
    particles: rows of one spacing's width along the profile axis,
    centred where the rows of the exported fluid lie. Returns (row
    centres, means)."""
    spacing = level["spacing"]
    axis, component = "xy"[reduce["axis"]], "v" + "xy"[reduce["component"]]
    first, count = rows
    sums, counts = [0.0] * count, [0] * count
    for y, v in zip(snapshot[axis], snapshot[component]):
        j = math.floor((y - first) / spacing + 0.5)
        if 0 <= j < count:
            sums[j] += v
            counts[j] += 1
    if 0 in counts:
        fail(f"level {level['label']}, step {step}: no fluid particle left in row "
             f"{counts.index(0)} of the profile")
    return [first + j * spacing for j in range(count)], [s / n for s, n in zip(sums, counts)]


def initial_rows(particles, level, reduce):
    """(centre of the lowest row, number of rows) of the exported fluid
    along the profile axis."""
    axis = reduce["axis"]
    coordinates = [p[axis] for p in particles if not p[8]]
    lowest, highest = min(coordinates), max(coordinates)
    return lowest, round((highest - lowest) / level["spacing"]) + 1


def surge_front(snapshot, level, reduce):
    """The largest coordinate along the front axis of the fluid particles
    closer than two spacings to the floor (along the other axis)."""
    along, across = "xy"[reduce["axis"]], "xy"[1 - reduce["axis"]]
    limit = reduce["floor"] + 2 * level["spacing"]
    near = [x for x, y in zip(snapshot[along], snapshot[across]) if y < limit]
    if not near:
        fail(f"level {level['label']}: no fluid particle within two spacings of the floor")
    return max(near)


def run_level(directory, problem, level, bench, ranks=MPI_RANKS):
    """Writes one level's data file and input script into its work folder
    and runs LAMMPS there on `ranks` MPI ranks. Returns (particles, work folder, steps run,
    total wall time, loop time, log text)."""
    particles_path = directory / level["particles"]
    particles = read_particles(particles_path, level, problem["domain"])
    masses = type_masses(particles, particles_path)
    bounds, boundary = box(particles, problem["domain"], level)
    work = directory / "work" / (f"{level['label']}-bench" if bench else level["label"])
    work.mkdir(parents=True, exist_ok=True)
    for old in work.glob("dump.*.txt"):
        old.unlink()
    steps = level.get("bench_steps", level["steps"]) if bench else level["steps"]
    write_data(work / "data.lmp", particles, bounds, masses)
    write_input(work / "in.lmp", problem, level, steps, boundary, dumps=not bench)
    total, loop, log = run_lammps(work, ranks)
    return particles, work, steps, total, loop, log


def bench_record(level, particles, total, loop, log):
    """The timing record that --bench prints, with the MPI ranks LAMMPS's
    log says the loop ran on."""
    # RUSAGE_CHILDREN's ru_maxrss (KiB on Linux) is the largest resident set
    # of any one waited-for descendant process: the largest LAMMPS rank.
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    ranks = int(LOOP_LINE.search(log).group(2))
    return {"label": level["label"], "dofs": len(particles), "setup_s": total - loop,
            "assembly_s": 0.0, "solve_s": loop, "total_s": total, "peak_rss_mib": peak,
            "cores": ranks}


def results_entry(problem, level, particles, work, steps, total, loop):
    """A level's entry in results.json: its counts, the reduced snapshots
    and LAMMPS's timings."""
    entry = {"label": level["label"], "particles": len(particles),
             "fluid_particles": level["fluid_particles"], "steps": steps,
             "time_step": level["time_step"]}
    if problem["kind"] == "sph-poiseuille":
        reduce = problem["reduce"]["profile"]
        rows = initial_rows(particles, level, reduce)
        entry["profiles"] = []
        for step, t, snapshot in snapshots(work, level):
            coordinate, value = velocity_profile(snapshot, rows, level, reduce, step)
            entry["profiles"].append({"step": step, "time": t, "coordinate": coordinate,
                                      "value": value})
    else:
        reduce = problem["reduce"]["front"]
        entry["front"] = [{"step": step, "time": t,
                           "position": surge_front(snapshot, level, reduce)}
                          for step, t, snapshot in snapshots(work, level)]
    entry["timing"] = {"setup_s": total - loop, "loop_s": loop, "total_s": total}
    return entry


def lammps_version(log):
    """LAMMPS's version as its log's first line states it."""
    match = re.match(r"LAMMPS \((.+)\)", log)
    return match.group(1) if match else "unknown"


def toml_string(value):
    """A TOML basic string (JSON's escapes are TOML's)."""
    return json.dumps(value)


def write_provenance(directory, command, wall, log):
    """`PROVENANCE.toml`: how the results were made, with which versions."""
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    lammps = shlex.join(["mpirun", "-np", str(MPI_RANKS), "lmp", *LMP_ARGUMENTS])
    lines = [
        'code = "LAMMPS"',
        f"command = {toml_string(command)}",
        f"date = {toml_string(now)}",
        f"wall_time_s = {wall:.3f}",
        f"installed_with = {toml_string(INSTALLED_WITH)}",
        f"mpi_ranks = {MPI_RANKS}",
        f"lammps_command = {toml_string(lammps + ' (in work/<label>/)')}",
        f"kernel = {toml_string(KERNEL)}",
        f"integrator = {toml_string(INTEGRATOR)}",
        f"walls = {toml_string(WALLS)}",
        "",
        "[versions]",
        f"lammps = {toml_string(lammps_version(log))}",
        f"lammps_pypi = {toml_string(importlib.metadata.version('lammps'))}",
        f"mpich = {toml_string(importlib.metadata.version('mpich'))}",
        f"python = {toml_string(platform.python_version())}",
    ]
    (directory / "PROVENANCE.toml").write_text("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", type=Path, help="a folder written by `vv export`")
    parser.add_argument("--level", help="run only the level with this label")
    parser.add_argument("--bench", action="store_true",
                        help="time LAMMPS on --level's bench_steps, without dumps")
    parser.add_argument("--ranks", type=int, default=MPI_RANKS,
                        help=f"MPI ranks of a --bench run (default {MPI_RANKS})")
    args = parser.parse_args()
    if args.bench and args.level is None:
        parser.error("--bench needs --level")
    if args.ranks < 1:
        parser.error(f"--ranks must be a positive number of MPI ranks, not {args.ranks}")
    if args.ranks != MPI_RANKS and not args.bench:
        parser.error(f"--ranks applies to --bench runs; the reference runs use {MPI_RANKS}")
    start = time.perf_counter()
    problem = load_problem(args.directory)
    levels = problem["levels"]
    if args.level is not None:
        levels = [level for level in levels if str(level["label"]) == args.level]
        if not levels:
            fail(f"{args.directory / 'problem.json'}: no level labelled {args.level!r}")
    if args.bench:
        particles, _, _, total, loop, log = run_level(
            args.directory, problem, levels[0], True, args.ranks)
        print(json.dumps(bench_record(levels[0], particles, total, loop, log)))
        return
    entries, first_log = [], None
    for level in levels:
        particles, work, steps, total, loop, log = run_level(
            args.directory, problem, level, False)
        entries.append(results_entry(problem, level, particles, work, steps, total, loop))
        first_log = first_log or log
    results = {"case": problem["case"], "code": "LAMMPS", "levels": entries}
    (args.directory / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    command = [relative(sys.executable), relative(__file__), relative(args.directory)]
    if args.level is not None:
        command += ["--level", args.level]
    write_provenance(args.directory, shlex.join(command), time.perf_counter() - start,
                     first_log)


if __name__ == "__main__":
    main()
