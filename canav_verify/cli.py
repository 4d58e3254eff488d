"""The ``canav`` command line: a thin layer that parses arguments and calls the library.

Exit codes (DESIGN 3.5): 0 certified / check passed / valid, 1 not certified / check failed /
an assumption fails, 2 bad input or usage. Bad input prints one line on stderr, no traceback, and
writes no output file.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from canav_verify import __version__
from canav_verify.errors import CanavError

EXIT_OK, EXIT_NOT_CERTIFIED, EXIT_BAD_INPUT = 0, 1, 2


def _load(workspace: str):
    """A workspace file path, or the name of a bundled scenario."""
    from canav_verify.scenarios import list_scenarios, load_scenario
    from canav_verify.workspace import load_workspace

    p = Path(workspace)
    if not p.exists() and workspace in list_scenarios():
        return load_scenario(workspace)
    return load_workspace(p)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="canav")
def cli():
    """canav-verify: certify or refute the convergence conditions of a communication-aware
    navigation function for a workspace file (or a bundled scenario name)."""


@cli.command("scenarios")
def scenarios_cmd():
    """List the bundled scenarios."""
    from canav_verify.scenarios import list_scenarios, load_scenario

    for name in list_scenarios():
        click.echo(f"{name:30s} {load_scenario(name).description}")


@cli.command("init")
@click.argument("scenario")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="File to write (default: SCENARIO.toml in the current folder).")
@click.option("--force", is_flag=True, help="Overwrite an existing file.")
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
    return sys.stderr.isatty()


@cli.command("certify")
@click.argument("workspace")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              help="Folder for certificate.json (and the reports when available).")
@click.option("--budget-s", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Total time budget in seconds (default: the file's certification.budget_s).")
@click.option("--gap", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Target relative gap of each bracket.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed.")
@click.option("--max-boxes", type=click.IntRange(min=1), default=None,
              help="Box budget of each bracket (deterministic budget).")
@click.option("--json", "as_json", is_flag=True, help="Print the certificate JSON on stdout.")
@click.option("--no-report", is_flag=True, help="Do not write report.html/report.pdf.")
def certify_cmd(workspace, out, budget_s, gap, seed, max_boxes, as_json, no_report):
    """Certify or refute the paper's convergence conditions for WORKSPACE."""
    from canav_verify._io import atomic_write_text
    from canav_verify.certificates.certify import certify

    ws = _load(workspace)
    with _progress_bar(_interactive() and not as_json) as cb:
        cert = certify(ws, budget_s=budget_s, gap=gap, seed=seed, max_boxes=max_boxes,
                       progress=cb)
    text = cert.to_json()
    if out:
        path = Path(out) / "certificate.json"
        atomic_write_text(path, text)
        if not no_report:
            _write_reports(cert.to_dict(), Path(out))
    if as_json:
        click.echo(text, nl=False)
    else:
        _print_conditions(cert.to_dict(), ws)
        if out:
            click.echo(f"wrote {Path(out) / 'certificate.json'}; re-check with: "
                       f"canav check {Path(out) / 'certificate.json'}")
    sys.exit(EXIT_OK if cert.certified else EXIT_NOT_CERTIFIED)


def _write_reports(cert_dict, out_dir):
    from canav_verify.report import render_report

    for path in render_report(cert_dict, out_dir).values():
        click.echo(f"wrote {path}", err=True)


def _print_conditions(cert, ws):
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from canav_verify.report._format import fmt_bracket
    from canav_verify.report.advice import verdict_rows

    con = Console()
    colour = {"holds": "green", "fails": "red", "inconclusive": "yellow"}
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
    sys.exit(EXIT_OK if rep.ok else EXIT_NOT_CERTIFIED)


@cli.command("derive")
@click.option("--out", "out", type=click.Path(file_okay=False), default="symbolic",
              show_default=True, help="Folder for derivation.md.")
def derive_cmd(out):
    """Write the closed-form derivation and the checks of the paper's identities."""
    from canav_verify.symbolic.document import write_derivation

    path = write_derivation(out)
    click.echo(f"wrote {path}")


@cli.command("channel")
@click.argument("workspace")
@click.option("--out", "out", type=click.Path(file_okay=False), required=True,
              help="Folder for snr_map.png/.svg and effective_workspace.json.")
def channel_cmd(workspace, out):
    """The SNR map, the virtual obstacles and the effective workspace of WORKSPACE."""
    from canav_verify.channel import write_channel_outputs

    ws = _load(workspace)
    paths = write_channel_outputs(ws, out)
    for p in paths.values():
        click.echo(f"wrote {p}")


@cli.command("simulate")
@click.argument("workspace")
@click.option("--runs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Monte Carlo runs.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed.")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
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
        from canav_verify.simulate.run import simulate_and_write, summary_lines

        if kappa_scan is not None:
            raise click.UsageError("--kappa-scan: needs --certificate")
        res, written = simulate_and_write(
            ws, runs=runs, seed=seed, out_dir=out, starts=starts or "workspace",
            integrator=integrator,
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
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              help="Folder for report.html/report.pdf (default: the certificate's folder).")
@click.option("--format", "formats", default="html,pdf", show_default=True,
              help="Comma-separated formats: html, pdf.")
@click.option("--simulation", "simulation", type=click.Path(dir_okay=False), default=None,
              help="A simulation.json (from canav simulate) to include.")
def report_cmd(certificate, out, formats, simulation):
    """Render CERTIFICATE as a self-contained HTML page and a PDF."""
    from canav_verify.certificates.checker import load_certificate
    from canav_verify.report import render_report

    data = load_certificate(certificate)
    sim = None
    if simulation:
        sim = load_certificate(simulation)  # plain JSON reader with field-named errors
    out_dir = Path(out) if out else Path(certificate).parent
    for path in render_report(data, out_dir, formats=formats, simulation=sim).values():
        click.echo(f"wrote {path}")

@cli.command("sweep")
@click.argument("workspace")
@click.option("--param", "params", multiple=True, required=True,
              help="NAME=START:STOP:N[:log], NAME in delta, epsilon, kappa, log10_mu, nu, "
                   "layout_seed (repeat for a grid).")
@click.option("--what", type=click.Choice(["certify", "simulate", "both"]), default="certify",
              show_default=True)
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local",
              show_default=True, help="Local process pool, or Dask distributed (extra 'dask').")
@click.option("--scheduler", default=None, help="Address of an existing Dask scheduler.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Worker processes.")
@click.option("--out", "out", type=click.Path(file_okay=False), required=True,
              help="Folder for results.csv, the figures and the finished points (resumable).")
@click.option("--budget-s", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Certification budget per point, in seconds.")
@click.option("--max-boxes", type=click.IntRange(min=1), default=None,
              help="Box budget per bracket per point.")
@click.option("--runs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Monte Carlo runs per point (--what simulate|both).")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed.")
@click.option("--retry-failed", is_flag=True, help="Recompute points recorded as failed.")
def sweep_cmd(workspace, params, what, executor, scheduler, workers, out, budget_s, max_boxes,
              runs, seed, retry_failed):
    """Certify and/or simulate WORKSPACE over a grid of gains (resumable)."""
    from canav_verify.sweep import run_sweep

    ws = _load(workspace)
    with _progress_bar(_interactive()) as cb:
        res = run_sweep(ws, list(params), what=what, executor=executor, scheduler=scheduler,
                        workers=workers, out_dir=out, budget_s=budget_s, max_boxes=max_boxes,
                        runs=runs, seed=seed, retry_failed=retry_failed,
                        progress=None if cb is None else (lambda d, t: cb(f"{d}/{t} points",
                                                                          d / max(t, 1))))
    failed = sum(1 for r in res.records if r.get("status") == "failed")
    click.echo(f"{len(res.records)} points ({res.computed} computed, {res.skipped} reused, "
               f"{failed} failed) in {res.seconds:.1f} s; wrote {Path(out) / 'results.csv'}")
    sys.exit(EXIT_OK if failed == 0 else EXIT_NOT_CERTIFIED)

@cli.command("schema")
@click.argument("what", type=click.Choice(["workspace", "certificate"]))
def schema_cmd(what):
    """Print the JSON Schema of a file format (workspace file or certificate.json)."""
    from canav_verify.schemas import current_schemas

    click.echo(json.dumps(current_schemas()[f"{what}.schema.json"], indent=2))


def main(argv=None):
    """Entry point of the ``canav`` console script."""
    try:
        cli.main(args=argv, prog_name="canav", standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        exc.show()
        sys.exit(EXIT_BAD_INPUT)
    except click.exceptions.Abort:
        click.echo("canav: aborted", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except CanavError as exc:
        click.echo(f"canav: error: {exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    sys.exit(EXIT_OK)


if __name__ == "__main__":  # pragma: no cover
    main()
