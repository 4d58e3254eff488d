"""The ``canav`` command line: a thin layer that parses arguments and calls the library.

Exit codes (DESIGN 3.5): 0 certified / check passed / valid, 1 not certified / check failed /
an assumption fails, 2 bad input or usage. Bad input and usage errors print one line on stderr,
``canav: error: ...`` (usage errors point to ``--help``), no traceback, and write no output file:
every input file goes through :mod:`canav_verify._input`, and every ``--out`` is checked for
writability while the arguments are parsed, before any work.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import hashlib
import json
import math
import os
import re
import signal
import sys
from pathlib import Path

import click

from canav_verify import __version__
from canav_verify._input import check_out_dir
from canav_verify.errors import CanavError

EXIT_OK, EXIT_NOT_CERTIFIED, EXIT_BAD_INPUT = 0, 1, 2

_QUIET = contextvars.ContextVar("canav_quiet", default=False)


def _load(workspace: str):
    """A workspace file path, or the name of a bundled scenario."""
    from canav_verify.scenarios import list_scenarios, load_scenario
    from canav_verify.workspace import load_workspace

    p = Path(workspace)
    if p.exists() or "/" in workspace or p.suffix.lower() in (".toml", ".json"):
        return load_workspace(p)  # a path: "cannot read ..." when it is missing
    names = list_scenarios()
    if workspace in names:
        return load_scenario(workspace)
    raise CanavError(f"workspace: no such file or bundled scenario {workspace!r} (bundled: "
                     f"{', '.join(names)})")


def _source(workspace: str):
    """The bytes behind ``workspace`` for its provenance SHA-256: a file's path, or a bundled
    scenario's text."""
    from canav_verify.scenarios import list_scenarios, scenario_text

    p = Path(workspace)
    if p.is_file():
        return p
    return scenario_text(workspace).encode("utf-8") if workspace in list_scenarios() else None


def _out_dir(ctx, param, value):
    """``--out`` callback: the folder can be created and written (checked before any work)."""
    if value is not None:
        check_out_dir(value, "--" + param.name.replace("_", "-"))
    return value


def _out_file(ctx, param, value):
    """``--out`` callback for a file: its folder can be created and written."""
    if value is not None:
        check_out_dir(Path(os.path.abspath(value)).parent, "--out")
    return value


def _certify_out(ctx, param, value):
    """``certify --out``: writable, and new, empty or a previous ``certify --out`` folder."""
    from canav_verify._io import check_replaceable

    if value is not None:
        check_out_dir(value, "--out")
        check_replaceable(value)
    return value


def _quiet_option(f):
    """Add ``--quiet``: nothing on stdout and no progress; errors still on stderr."""

    @click.option("--quiet", "-q", is_flag=True,
                  help="Print nothing on stdout and show no progress (errors still go to "
                       "stderr; the exit code tells the outcome).")
    @functools.wraps(f)
    def wrapper(*args, quiet, **kwargs):
        if not quiet:
            return f(*args, **kwargs)
        token = _QUIET.set(True)
        try:
            with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):
                return f(*args, **kwargs)
        finally:
            _QUIET.reset(token)

    return wrapper


@contextlib.contextmanager
def _spinner(text: str, enabled: bool = True):
    """A rich status spinner on stderr, on a terminal only (not with --quiet or --json)."""
    if not (enabled and _interactive()):
        yield
        return
    with _stderr_console().status(text):
        yield


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="canav")
def cli():
    """canav-verify: certify or refute the convergence conditions of a communication-aware
    navigation function for a workspace file (or a bundled scenario name)."""


@cli.command("scenarios")
@click.option("--json", "as_json", is_flag=True, help="Print the list as JSON on stdout.")
@_quiet_option
def scenarios_cmd(as_json):
    """List the bundled scenarios."""
    from canav_verify.scenarios import list_scenarios, load_scenario

    rows = [(name, load_scenario(name).description) for name in list_scenarios()]
    if as_json:
        click.echo(json.dumps([{"name": n, "description": d} for n, d in rows], indent=1))
        return
    for name, description in rows:
        click.echo(f"{name:30s} {description}")


@cli.command("init")
@click.argument("scenario")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None, callback=_out_file,
              help="File to write (default: SCENARIO.toml in the current folder).")
@click.option("--force", is_flag=True, help="Overwrite an existing file.")
@_quiet_option
def init_cmd(scenario, out, force):
    """Write a bundled SCENARIO to a workspace file to start from."""
    from canav_verify._io import atomic_write_text
    from canav_verify.scenarios import scenario_text

    text = scenario_text(scenario)
    path = Path(out) if out else Path(f"{scenario}.toml")
    if path.exists() and not force:
        raise CanavError(f"--out: {str(path)!r} exists (use --force to overwrite)")
    atomic_write_text(path, text)
    click.echo(f"wrote {path}")


@cli.command("validate")
@click.argument("workspace")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
@_quiet_option
def validate_cmd(workspace, as_json):
    """Validate WORKSPACE and check the paper's feasibility assumptions."""
    from canav_verify.feasibility import check_assumptions

    ws = _load(workspace)
    checks = check_assumptions(ws)
    ok = all(c.passed is not False for c in checks)
    if as_json:
        click.echo(json.dumps({
            "workspace": ws.name or workspace,
            "valid": True,
            "assumptions": [c.__dict__ for c in checks],
        }, indent=2))
    else:
        _print_summary(ws, checks)
    sys.exit(EXIT_OK if ok else EXIT_NOT_CERTIFIED)


def _print_summary(ws, checks):
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    nav = ws.navigation
    cert = ws.certification
    con.print(f"[bold]{escape(ws.name or 'workspace')}[/bold]: valid")
    con.print(
        f"  N = {ws.n_robots} robots, M = {ws.n_obstacles} obstacles, "
        f"R = {ws.workspace.radius:g} m, r_s = {ws.sensing.r_s:g} m, "
        f"receiver = {ws.channel.receiver if ws.channel.enabled else 'perfect link'}"
    )
    con.print(
        f"  gains: nu = {ws.objective.nu:g}, kappa = {nav.kappa:g}, "
        f"log10 mu = {nav.log10_mu_value:g}, delta = {cert.delta:g}, epsilon = {cert.epsilon:g}, "
        f"sigma_max(Phi) = {ws.target.sigma_max_Phi:g}"
    )
    table = Table(title="feasibility assumptions (real geometry, closed form)")
    table.add_column("assumption")
    table.add_column("result")
    table.add_column("margin", justify="right")
    table.add_column("detail")
    for c in checks:
        res = {True: "[green]pass[/green]", False: "[red]fail[/red]", None: "undecided"}[c.passed]
        table.add_row(escape(c.statement), res, f"{c.margin:.4g}", escape(c.detail))
    con.print(table)


def _progress_bar(enabled: bool):
    """A rich progress bar on stderr (a terminal only), as a ``(stage, fraction)`` callback."""
    import contextlib

    if not enabled:
        return contextlib.nullcontext(None)

    @contextlib.contextmanager
    def bar():
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description:30s}"), BarColumn(), TimeElapsedColumn(),
                      transient=True, console=_stderr_console()) as prog:
            task = prog.add_task("starting", total=1.0)

            def cb(stage, frac):
                prog.update(task, description=str(stage), completed=float(frac))

            yield cb

    return bar()


def _stderr_console():
    from rich.console import Console

    return Console(stderr=True)


def _interactive() -> bool:
    return sys.stderr.isatty() and not _QUIET.get()


@cli.command("certify")
@click.argument("workspace")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              callback=_certify_out,
              help="Folder for certificate.json, report.html and report.pdf: written into a "
                   "fresh folder beside it, which replaces it when everything is written.")
@click.option("--budget-s", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Total time budget in seconds (default: the file's certification.budget_s).")
@click.option("--gap", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Target relative gap of each bracket (default: the file's "
                   "certification.gap).")
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of the witness search (default: the file's certification.seed).")
@click.option("--max-boxes", type=click.IntRange(min=1), default=None,
              help="Box budget of each bracket, a deterministic budget (default: the file's "
                   "certification.max_boxes).")
@click.option("--find-kappa", "find_kappa", default=None, metavar="LO:HI",
              callback=lambda ctx, param, value: _kappa_range(value),
              help="Also bracket the smallest kappa in [LO, HI] for which the navigation-function "
                   "certificate NF holds (bisection in log kappa), beside the paper's T.")
@click.option("--json", "as_json", is_flag=True, help="Print the certificate JSON on stdout.")
@click.option("--no-report", is_flag=True, help="Do not write report.html/report.pdf.")
@_quiet_option
def certify_cmd(workspace, out, budget_s, gap, seed, max_boxes, find_kappa, as_json, no_report):
    """Certify or refute the paper's convergence conditions for WORKSPACE (a file or a bundled
    scenario name)."""
    from canav_verify._io import atomic_write_text, staged_folder
    from canav_verify.certificates.certify import certify

    ws = _load(workspace)
    with _progress_bar(_interactive() and not as_json) as cb:
        cert = certify(ws, budget_s=budget_s, gap=gap, seed=seed, max_boxes=max_boxes,
                       find_kappa=find_kappa, progress=cb, workspace_source=_source(workspace))
    text = cert.to_json()
    for line in () if _QUIET.get() else cert.warnings:  # issue 16 (brackets): the cap bound
        click.echo(line, err=True)
    if out:
        with staged_folder(out) as tmp:
            atomic_write_text(tmp / "certificate.json", text)
            if not no_report:
                sha = hashlib.sha256(text.encode("utf-8")).hexdigest()
                _write_reports(cert.to_dict(), tmp, sha, not as_json)
        for name in ("report.html", "report.pdf") if not (no_report or _QUIET.get()) else ():
            click.echo(f"wrote {Path(out) / name}", err=True)
    if as_json:
        click.echo(text, nl=False)
    else:
        _print_navigation(cert.to_dict())
        _print_conditions(cert.to_dict(), ws)
        if out:
            click.echo(f"wrote {Path(out) / 'certificate.json'}; re-check with: "
                       f"canav check {Path(out) / 'certificate.json'}")
    sys.exit(EXIT_OK if cert.certified else EXIT_NOT_CERTIFIED)


def _kappa_range(value):
    """``"LO:HI"`` with ``0 < LO < HI`` (both finite), or None."""
    if value is None:
        return None
    lo, sep, hi = value.partition(":")
    try:
        lo, hi = float(lo), float(hi)
    except ValueError:
        lo = hi = math.nan
    if not sep or not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise click.BadParameter(f"must be LO:HI with 0 < LO < HI, got {value!r}",
                                 param_hint="'--find-kappa'")
    return (lo, hi)


def _print_navigation(cert):
    """The navigation-function verdict first: it is what a team can be certified by."""
    nav = cert["conditions"]["navigation"]
    mt = cert["conditions"]["moving_target"]
    if nav["verdict"] == "holds":
        click.echo("navigation function certified for every target position in the region "
                   f"(kappa = {nav['kappa']:g}, delta = {nav['delta']:g})")
        if mt["static"]:
            click.echo("static target (Phi = 0): certified (the moving-target condition holds "
                       "trivially)")
        elif mt["verdict"] == "holds":
            click.echo(f"moving target: psi decreases on F3 under the {mt['law']} law at its "
                       "gain: certified")
        else:
            click.echo(f"moving target: the moving-target guarantee is missing for the "
                       f"{mt['law']} law ({mt['verdict']}): not certified")
    elif nav["verdict"] == "fails":
        click.echo(f"navigation function refuted: a spurious local minimum is proved at kappa = "
                   f"{nav['kappa']:g} (see the findings)")
    else:
        click.echo(f"navigation function: inconclusive ({nav['message']})")
    kb = nav.get("kappa_bracket")
    if kb:
        click.echo(f"smallest certified kappa in ({kb['lower']}, {kb['upper']}] "
                   f"({kb['status']}); the paper's T(eq 32) <= {nav.get('paper_T_eq32')}")


def _write_reports(cert_dict, out_dir, sha, progress):
    from canav_verify.report import render_report

    with _spinner("rendering report.html and report.pdf", progress):
        render_report(cert_dict, out_dir, certificate_sha256=sha)


def _print_conditions(cert, ws):
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from canav_verify.report._format import fmt_bracket
    from canav_verify.report.advice import verdict_rows

    con = Console()
    colour = {"holds": "green", "fails": "red", "inconclusive": "yellow",
              "not-applicable": "blue"}  # issue 17
    table = Table(title=f"{escape(ws.name or 'workspace')}: {cert['verdict']}"
                        f"{' (certified)' if cert['certified'] else ' (not certified)'}")
    for col in ("condition", "verdict", "bracket", "gain", "what would make it hold"):
        table.add_column(col)
    rows = verdict_rows(cert["conditions"], cert["quantities"], n_robots=len(ws.robots))
    for r in rows:
        table.add_row(escape(f"{r.condition}: {r.requirement}"),
                      f"[{colour[r.verdict]}]{r.verdict}[/{colour[r.verdict]}]",
                      escape(f"{r.bracket_label} in {fmt_bracket(*r.bracket)}" if r.bracket
                             else r.bracket_label),
                      escape(f"{r.gain_label} = {r.gain}"),
                      escape(r.hint))
    con.print(table)
    q = Table(title="bounded quantities")
    for col in ("quantity", "kind", "lower", "upper", "status", "boxes", "s"):
        q.add_column(col)
    for name, b in cert["quantities"].items():
        q.add_row(escape(name), b["kind"], str(b["lower"]), str(b["upper"]), b["status"],
                  str(b["boxes"]), f"{b['seconds']:.2f}")
    con.print(q)
    for f in cert["findings"]:
        con.print(f"[bold]finding ({escape(f['kind'])}):[/bold] {escape(f['text'])}")


@cli.command("check")
@click.argument("certificate", type=click.Path(dir_okay=False))
@click.option("--prec", type=click.IntRange(min=53), default=64,
              help="arb working precision of the replays, in bits.")
@click.option("--json", "as_json", is_flag=True, help="Print the check report as JSON.")
@_quiet_option
def check_cmd(certificate, prec, as_json):
    """Re-verify CERTIFICATE independently (arb ball arithmetic)."""
    from canav_verify.certificates.checker import check_certificate, load_certificate

    data = load_certificate(certificate)
    with _progress_bar(_interactive() and not as_json) as cb:
        rep = check_certificate(data, prec=prec, progress=cb)
    if as_json:
        click.echo(json.dumps({"ok": rep.ok, "seconds": rep.seconds,
                               "items": [i.__dict__ for i in rep.items]}, indent=1))
    else:
        for i in rep.items:
            if not i.ok:
                click.echo(f"FAILED {i.name}: {i.message}")
        n_bad = len(rep.failures)
        click.echo(f"{'check passed' if rep.ok else 'check FAILED'}: {len(rep.items) - n_bad} "
                   f"of {len(rep.items)} items verified in {rep.seconds:.1f} s")
        if not _QUIET.get():
            click.echo(_verified_summary(rep))
    sys.exit(EXIT_OK if rep.ok else EXIT_NOT_CERTIFIED)


def _verified_summary(rep) -> str:
    """What the check vouches for (issue 20): trees and leaves, witnesses, derived numbers,
    verdicts and findings re-derived; and the metadata it leaves unchecked."""
    from canav_verify.checker import UNCHECKED

    ok = [i for i in rep.items if i.ok]
    trees = [i for i in ok if i.name.endswith(":sound-side") or i.name.endswith(":proof")
             or i.name.startswith("validity:") and not i.name.endswith(":verdict")]
    leaves = sum(int(m.group(1)) for i in trees
                 for m in [re.match(r"(\d+) leaves", i.message)] if m)
    witnesses = sum(i.name.endswith(":witness") or i.name.endswith(":failure_witness")
                    for i in ok)
    verdicts = sum(i.name.endswith(":verdict") or i.name == "verdict" for i in ok)
    numbers = len(ok) - len(trees) - witnesses - verdicts - sum(
        i.name in ("schema", "findings", "quantities:names") for i in ok)
    found = next((i.message for i in ok if i.name == "findings"), "findings not verified")
    return (f"verified: {len(trees)} proof trees ({leaves:,} leaves), {witnesses} witnesses, "
            f"{numbers} recorded numbers, {verdicts} verdicts, {found}; not re-checked "
            f"(metadata): {', '.join(UNCHECKED)}")


@cli.command("derive")
@click.option("--out", "out", type=click.Path(file_okay=False), default="symbolic",
              show_default=True, callback=_out_dir, help="Folder for derivation.md.")
@click.option("--json", "as_json", is_flag=True, help="Print the path written as JSON.")
@_quiet_option
def derive_cmd(out, as_json):
    """Write the closed-form derivation and the checks of the paper's identities."""
    from canav_verify.symbolic.document import write_derivation

    with _spinner("deriving and checking the identities (about 20 s)", not as_json):
        path = write_derivation(out)
    click.echo(json.dumps({"wrote": [str(path)]}) if as_json else f"wrote {path}")


@cli.command("channel")
@click.argument("workspace")
@click.option("--out", "out", type=click.Path(file_okay=False), required=True,
              callback=_out_dir, help="Folder for snr_map.png/.svg and effective_workspace.json.")
@click.option("--json", "as_json", is_flag=True,
              help="Print the effective workspace (the content of effective_workspace.json).")
@_quiet_option
def channel_cmd(workspace, out, as_json):
    """The SNR map, the virtual obstacles and the effective workspace of WORKSPACE: prints R'
    and every obstacle disc of the model (real and virtual)."""
    from canav_verify._input import read_json
    from canav_verify.channel import write_channel_outputs

    ws = _load(workspace)
    with _spinner("computing the SNR map and the effective workspace", not as_json):
        paths = write_channel_outputs(ws, out)
    data = read_json(paths["json"], "effective workspace")
    if as_json:
        click.echo(json.dumps(data, indent=1))
        return
    _print_effective(data)
    for p in paths.values():
        click.echo(f"wrote {p}")


def _print_effective(data: dict):
    """R' and the M' obstacle discs of an ``effective_workspace.json``."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    click.echo(f"R' = {data['radius']:.6g} m (R = {data['workspace_radius']:.6g} m; limited by "
               f"{data.get('radius_limited_by', '')}); {len(data['obstacles'])} obstacle disc(s) "
               f"in the model, {len(data['virtual_obstacles'])} virtual")
    table = Table(title="obstacle discs of the effective workspace (eq 13)")
    for col in ("#", "name", "kind", "center (m)", "radius (m)"):
        table.add_column(col)
    for k, o in enumerate(data["obstacles"]):
        c, source = o["center"], str(o.get("source", ""))
        kind = "real" if source == "real" else f"virtual ({source})"
        table.add_row(str(k), escape(str(o.get("name") or "")), escape(kind),
                      f"({c[0]:.4g}, {c[1]:.4g})", f"{o['radius']:.4g}")
    Console().print(table)


@cli.command("simulate")
@click.argument("workspace")
@click.option("--runs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Monte Carlo runs.")
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of the runs (default: the file's simulation.seed).")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None, callback=_out_dir,
              help="Folder for simulation.json, trajectories.npz and the figures.")
@click.option("--starts", type=click.Choice(["workspace", "uniform", "adversarial", "mixed"]),
              default=None,
              help="Initial conditions: the file's starts (default), uniform over the free "
                   "space, adversarial (near obstacles and other robots) or mixed (default "
                   "with --certificate, which needs starts spread through F').")
@click.option("--integrator", type=click.Choice(["rk4", "adaptive"]), default="rk4",
              show_default=True, help="Vectorized fixed-step RK4 or solve_ivp with events.")
@click.option("--law", type=click.Choice(["paper", "scheduled", "psi"]), default=None,
              help="Control law: the paper's u = -mu grad phi, footnote 3's gain-scheduled mu, "
                   "or u = -mu grad psi (same directions, no plateau). Default: the file's "
                   "[simulation] law.")
@click.option("--certificate", "certificate", type=click.Path(dir_okay=False), default=None,
              help="Cross-check the gains and claims of this certificate.")
@click.option("--kappa-scan", "kappa_scan", default=None, metavar="K1,K2,...",
              help="With --certificate holding conditions.navigation: repeat the check at "
                   "these kappas and report the empirical threshold.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@_quiet_option
def simulate_cmd(workspace, runs, seed, out, starts, integrator, law, certificate, kappa_scan,
                 as_json):
    """Run the reference simulator (eqs 2-5, u = -mu grad phi) on WORKSPACE."""
    ws = _load(workspace)
    if certificate:
        from canav_verify.certificates.checker import load_certificate
        from canav_verify.simulate.run import certificate_check

        cert = load_certificate(certificate)
        summary, lines, written, ok = certificate_check(
            ws, cert, runs=runs, seed=ws.simulation.seed if seed is None else seed,
            starts=starts or "mixed", integrator=integrator, law=law, kappa_scan=kappa_scan,
            out_dir=out, workspace_label=workspace)
        if as_json:
            click.echo(json.dumps(summary, indent=1, default=str))
        else:
            for line in lines:
                click.echo(line)
            for path in written.values():
                click.echo(f"wrote {path}")
    else:
        from canav_verify.report.trajectories import phi_landscape_figure
        from canav_verify.simulate.run import simulate_and_write, summary_lines

        if kappa_scan is not None:
            raise click.UsageError("--kappa-scan: needs --certificate")
        res, written = simulate_and_write(
            ws, runs=runs, seed=seed, out_dir=out, starts=starts or "workspace",
            integrator=integrator, landscape=phi_landscape_figure,
            **({} if law is None else {"law": law}))
        ok = True
        if as_json:
            click.echo(json.dumps(res.to_dict(), indent=1, default=str))
        else:
            for line in summary_lines(res.to_dict()):
                click.echo(line)
            for path in written.values():
                click.echo(f"wrote {path}")
    sys.exit(EXIT_OK if ok else EXIT_NOT_CERTIFIED)


@cli.command("report")
@click.argument("certificate", type=click.Path(dir_okay=False))
@click.option("--out", "out", type=click.Path(file_okay=False), default=None, callback=_out_dir,
              help="Folder for report.html/report.pdf (default: the certificate's folder).")
@click.option("--format", "formats", type=click.Choice(["html", "pdf", "html,pdf"]),
              default="html,pdf", show_default=True, help="Which documents to write.")
@click.option("--simulation", "simulation", type=click.Path(dir_okay=False), default=None,
              help="A simulation.json (from canav simulate) to include.")
@click.option("--verify", is_flag=True,
              help="Write nothing: check that the reports in the folder render CERTIFICATE "
                   "(the SHA-256 they record); exit 1 if one does not.")
@click.option("--json", "as_json", is_flag=True, help="Print what was written (or verified) "
                                                      "as JSON.")
@_quiet_option
def report_cmd(certificate, out, formats, simulation, verify, as_json):
    """Render CERTIFICATE as a self-contained HTML page and a PDF (each records the SHA-256 of
    the certificate it renders)."""
    from canav_verify._input import load_certificate, read_json, sha256_file
    from canav_verify.report import render_report
    from canav_verify.report.render import folder_mismatch

    data = load_certificate(certificate)
    sha = sha256_file(certificate)
    out_dir = Path(out) if out else Path(certificate).parent
    if verify:
        why = folder_mismatch(out_dir, certificate)
        if as_json:
            click.echo(json.dumps({"certificate_sha256": sha, "ok": why is None, "reason": why}))
        else:
            click.echo(f"reports do not match: {why}" if why else
                       f"the reports in {out_dir} render {certificate} (SHA-256 {sha})")
        sys.exit(EXIT_OK if why is None else EXIT_NOT_CERTIFIED)
    other = out_dir / "certificate.json"
    if other.is_file() and not other.samefile(certificate) and sha256_file(other) != sha:
        raise CanavError(f"--out: {str(out_dir)!r} holds another certificate.json; reports of "
                         f"{str(certificate)!r} there would not match it (give another --out)")
    sim = read_json(simulation, "simulation") if simulation else None
    with _spinner("rendering the report", not as_json):
        paths = render_report(data, out_dir, formats=formats, simulation=sim,
                              certificate_sha256=sha)
    if as_json:
        click.echo(json.dumps({"certificate_sha256": sha,
                               "wrote": [str(p) for p in paths.values()]}))
    else:
        for path in paths.values():
            click.echo(f"wrote {path}")


@cli.command("sweep")
@click.argument("workspace")
@click.option("--param", "params", multiple=True, required=True,
              help="NAME=START:STOP:N[:log], NAME in delta, epsilon, kappa, log10_mu, nu, "
                   "layout_seed (repeat for a grid).")
@click.option("--what", type=click.Choice(["certify", "simulate", "both"]), default="certify",
              show_default=True,
              help="At each point: certify the conditions, run the simulator, or both.")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local",
              show_default=True, help="Local process pool, or Dask distributed (extra 'dask').")
@click.option("--scheduler", default=None, help="Address of an existing Dask scheduler.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Worker processes.")
@click.option("--out", "out", type=click.Path(file_okay=False), required=True, callback=_out_dir,
              help="Folder for results.csv, the figures and the finished points (resumable).")
@click.option("--budget-s", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Certification budget per point, in seconds.")
@click.option("--max-boxes", type=click.IntRange(min=1), default=None,
              help="Box budget per bracket per point.")
@click.option("--runs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Monte Carlo runs per point (--what simulate|both).")
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of every point (default: the file's certification.seed and "
                   "simulation.seed).")
@click.option("--retry-failed", is_flag=True, help="Recompute points recorded as failed.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@_quiet_option
def sweep_cmd(workspace, params, what, executor, scheduler, workers, out, budget_s, max_boxes,
              runs, seed, retry_failed, as_json):
    """Certify and/or simulate WORKSPACE over a grid of gains (resumable)."""
    from canav_verify.sweep import run_sweep

    ws = _load(workspace)
    with _progress_bar(_interactive() and not as_json) as cb:
        res = run_sweep(ws, list(params), what=what, executor=executor, scheduler=scheduler,
                        workers=workers, out_dir=out, budget_s=budget_s, max_boxes=max_boxes,
                        runs=runs, seed=seed, retry_failed=retry_failed,
                        progress=None if cb is None else (lambda d, t: cb(f"{d}/{t} points",
                                                                          d / max(t, 1))))
    failed = sum(1 for r in res.records if r.get("status") == "failed")
    if as_json:
        click.echo(json.dumps({"points": len(res.records), "computed": res.computed,
                               "reused": res.skipped, "failed": failed, "seconds": res.seconds,
                               "results": str(Path(out) / "results.csv")}))
        sys.exit(EXIT_OK if failed == 0 else EXIT_NOT_CERTIFIED)
    click.echo(f"{len(res.records)} points ({res.computed} computed, {res.skipped} reused, "
               f"{failed} failed) in {res.seconds:.1f} s; wrote {Path(out) / 'results.csv'}")
    sys.exit(EXIT_OK if failed == 0 else EXIT_NOT_CERTIFIED)

@cli.command("schema")
@click.argument("what", type=click.Choice(["workspace", "certificate"]), metavar="WHAT")
@_quiet_option
def schema_cmd(what):
    """Print the JSON Schema of a file format (workspace file or certificate.json)."""
    from canav_verify.schemas import current_schemas

    click.echo(json.dumps(current_schemas()[f"{what}.schema.json"], indent=2))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _usage_line(exc: click.UsageError) -> str:
    """Click's three-line usage error as one line with a pointer to ``--help``."""
    path = exc.ctx.command_path if exc.ctx is not None else "canav"
    return f"canav: error: {_one_line(exc.format_message())} (see '{path} --help')"


def _terminate(signum, frame):
    """SIGTERM unwinds like an exception, so staged output folders are removed."""
    raise SystemExit(128 + signum)


def main(argv=None):
    """Entry point of the ``canav`` console script."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        cli.main(args=argv, prog_name="canav", standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.exceptions.NoArgsIsHelpError as exc:
        click.echo(exc.ctx.get_help() if exc.ctx is not None else _usage_line(exc), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except click.UsageError as exc:
        click.echo(_usage_line(exc), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except click.ClickException as exc:
        click.echo(f"canav: error: {_one_line(exc.format_message())}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except click.exceptions.Abort:
        click.echo("canav: aborted", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except CanavError as exc:
        click.echo(f"canav: error: {_one_line(exc)}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    sys.exit(EXIT_OK)


if __name__ == "__main__":  # pragma: no cover
    main()
