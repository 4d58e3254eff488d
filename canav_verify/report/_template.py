"""The Jinja2 template and the CSS of the HTML report (kept in Python so that it ships with
the package without package data). Self-contained: inline CSS and SVG, no script, no network."""

CSS = """
:root { --holds: #1a7f37; --fails: #c62828; --inconclusive: #b26a00; --ink: #1f2328;
        --muted: #59636e; --line: #d0d7de; --soft: #f6f8fa; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", "Segoe UI", Helvetica, Arial, sans-serif; color: var(--ink);
       margin: 0; line-height: 1.45; font-size: 15px; background: #fff; }
header { background: var(--soft); border-bottom: 1px solid var(--line); padding: 18px 28px; }
header h1 { margin: 0 0 6px 0; font-size: 24px; }
header p { margin: 4px 0; color: var(--muted); }
nav { padding: 8px 28px; border-bottom: 1px solid var(--line); font-size: 13px;
      position: sticky; top: 0; z-index: 10; background: #fff; }
nav a { margin-right: 14px; color: #0550ae; text-decoration: none; }
main { padding: 8px 28px 40px 28px; max-width: 1180px; }
h2 { font-size: 20px; border-bottom: 1px solid var(--line); padding-bottom: 4px;
     margin-top: 34px; }
h3 { font-size: 16px; margin: 22px 0 6px 0; }
table { border-collapse: collapse; margin: 8px 0 14px 0; font-size: 13px; width: 100%; }
th, td { border: 1px solid var(--line); padding: 4px 7px; text-align: left;
         vertical-align: top; }
th { background: var(--soft); font-weight: 600; }
td.num { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; white-space: nowrap; }
td.num .note { white-space: normal; display: block; min-width: 14em; font-family: inherit; }
td.mono, code, .formula { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; }
td.small { font-size: 11.5px; color: var(--muted); }
.verdict { font-weight: 700; text-transform: uppercase; font-size: 12px; letter-spacing: .03em;
           padding: 2px 7px; border-radius: 4px; color: #fff; white-space: nowrap;
           display: inline-block; }
.verdict.holds { background: var(--holds); }
.verdict.fails { background: var(--fails); }
.verdict.inconclusive { background: var(--inconclusive); }
.verdict.impossible { background: #7b1fa2; }
.unchecked { color: var(--muted); font-size: 11px; }
section { scroll-margin-top: 40px; }
.finding, h3 { scroll-margin-top: 40px; }
.badge { font-size: 18px; padding: 4px 12px; }
.facts { width: auto; }
.facts th { width: 260px; }
figure { margin: 12px 0 22px 0; }
figure svg { width: 100%; height: auto; max-width: 980px; display: block; }
figure.narrow svg { max-width: 640px; }
figcaption { color: var(--muted); font-size: 13px; margin-top: 4px; }
.formula { background: var(--soft); border-left: 3px solid var(--line); padding: 3px 10px;
           margin: 3px 0; white-space: pre-wrap; font-size: 13.5px; }
.note { color: var(--muted); font-size: 13px; }
.missing { color: var(--inconclusive); font-size: 13px; }
.finding { border: 1px solid var(--line); border-radius: 6px; padding: 4px 14px 8px 14px;
           margin: 14px 0; }
pre.cmd { background: #0d1117; color: #e6edf3; padding: 10px 14px; border-radius: 6px;
          font-size: 14px; }
@media (max-width: 900px) {
  body { font-size: 14px; } main, header, nav { padding-left: 12px; padding-right: 12px; }
  table { font-size: 12px; } td.num { white-space: normal; overflow-wrap: anywhere; }
  th, td { padding: 3px 4px; } .facts th { width: auto; }
  td.small { overflow-wrap: anywhere; }
  /* a table wider than the screen scrolls inside itself, never the page */
  table { display: block; max-width: 100%; overflow-x: auto; } }
@media print {
  @page { size: A4; margin: 14mm; }
  body { font-size: 10pt; } nav { display: none; } header { background: none; }
  main { max-width: none; padding: 0; }
  figure, .finding, tr, .formula { break-inside: avoid; }
  h2, h3 { break-after: avoid; }
  table { font-size: 8pt; } td.small { min-width: 16ch; overflow-wrap: anywhere; }
  td.num { white-space: normal; }
  a { color: inherit; text-decoration: none; } }
"""

TEMPLATE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="canav-verify">
{% if certificate_sha256 %}<meta name="canav-certificate-sha256" content="{{ certificate_sha256 }}">
{% endif %}<title>{{ r.title }}</title>
<style>{{ css }}</style>
</head>
<body>
{% macro mark(field) -%}
{% if r.is_unchecked(field) %}<sup class="unchecked" title="metadata: not re-checked by canav check">†</sup>{% endif %}
{%- endmacro %}
{% macro verdict(v, cls="") -%}
<span class="verdict {{ v }} {{ cls }}">{{ v }}</span>
{%- endmacro %}
{% macro fig(key, narrow=False) -%}
{% set f = figures.get(key) %}
{% if f and f.svg %}
<figure id="fig-{{ key }}"{% if narrow %} class="narrow"{% endif %}>{{ f.svg_markup }}
<figcaption>Figure: {{ f.caption }}</figcaption></figure>
{% elif f and f.error %}
<p class="missing">Figure "{{ f.title }}" could not be drawn: {{ f.error }}</p>
{% endif %}
{%- endmacro %}
<header>
<h1>{{ r.title }}{{ mark("workspace.name") }}</h1>
<p>{{ r.description }}{% if r.description %}{{ mark("workspace.description") }}{% endif %}</p>
<p>Overall verdict: {{ verdict(r.verdict, "badge") }}
&nbsp; {{ r.verdict_text }}</p>
</header>
<nav>
<a href="#summary">Summary</a><a href="#geometry">Geometry</a><a href="#workspace">Workspace</a>{% if figures.get("snr") %}<a href="#snr">SNR map</a>{% endif %}<a href="#landscape">φ landscape</a><a href="#bounds">Bounds</a><a href="#conditions">Conditions</a><a href="#findings">Findings</a>{% if r.simulation %}<a href="#simulation">Simulation</a>{% endif %}{% if r.sweep %}<a href="#sweeps">Sweeps</a>{% endif %}<a href="#provenance">Provenance</a>
</nav>
<main>
<section id="summary">
<h2>1. Summary verdicts</h2>
<table>
<tr><th>condition</th><th>requirement</th><th>verdict</th><th>bracket</th><th>gain</th><th>what would make it hold</th></tr>
{% for row in r.verdict_rows %}
<tr><td><a href="#cond-{{ row.key }}">{{ row.condition }}</a></td><td>{{ row.requirement }}</td><td>{{ verdict(row.verdict_label) }}</td>
<td class="num">{{ row.bracket_text }}</td><td class="num">{{ row.gain_label }} = {{ row.gain }}</td><td>{{ row.hint }}{% if row.findings %}<br><span class="note">See {% for i, k in row.findings %}<a href="#finding-{{ i }}">finding {{ i }}</a> ({{ k }}){% if not loop.last %}, {% endif %}{% endfor %}.</span>{% endif %}</td></tr>
{% endfor %}
</table>
<p class="note">A condition <b>holds</b> when the sound side of its bracket proves it,
<b>fails</b> when the witness side disproves it, and is <b>inconclusive</b> otherwise;
<b>impossible</b> marks a failure that a finding proves for every gain and budget.
Printed brackets are rounded outward (lower side down, upper side up) to 4 significant digits;
the certificate holds the exact doubles.</p>
<h3 id="deployment">Deployment and gains</h3>
<table class="facts">
{% for k, v in r.facts %}<tr><th>{{ k }}</th><td>{{ v }}</td></tr>
{% endfor %}</table>
</section>

<section id="workspace">
<h2>2. Workspace</h2>
{{ fig("workspace", narrow=True) }}
{% if figures.get("snr") %}
<h3 id="snr">SNR map and threshold contour</h3>
{{ fig("snr", narrow=True) }}
{% if figures.get("noise-variance") %}
<h3 id="noise-variance">Noise variance σ²(q) (eq 51) with the trajectories</h3>
{{ fig("noise-variance") }}
{% endif %}
{% elif not r.channel_enabled %}
<p class="note">The channel is disabled (perfect link): no SNR map, no virtual obstacles.</p>
{% endif %}
<h3 id="geometry">Geometry and channel</h3>
<p class="note">As the workspace file names them; the certificate's keys <code>robot&lt;i&gt;</code>
and <code>obstacle&lt;k&gt;</code> are given for reading <code>certificate.json</code>. Coordinates and
radii in metres, the workspace file's frame.</p>
<table>
<tr><th>what</th><th>name</th><th>centre</th><th>radius</th><th>note</th></tr>
{% for g in r.geometry %}<tr><td>{{ g.what }}</td><td>{{ g.name }}</td><td class="num">{{ g.center }}</td><td class="num">{{ g.radius }}</td><td>{{ g.note }}</td></tr>
{% endfor %}</table>
<table class="facts">
{% for k, v in r.channel %}<tr><th>{{ k }}</th><td>{{ v }}</td></tr>
{% endfor %}</table>
</section>

<section id="landscape">
<h2>3. φ landscape (single-robot slice, as in the paper's Fig. 2)</h2>
{{ fig("landscape") }}
{% if figures.get("trajectories") and not r.simulation %}
<h3>Trajectories (as in the paper's Figs. 3-5)</h3>
{{ fig("trajectories") }}
{% endif %}
</section>

<section id="bounds">
<h2>4. Bounds</h2>
<p class="note">For a sup the lower side is attained at the witness and the upper side is sound;
for an inf the other way round. Gap: (upper − lower) / max(|lower|, |upper|).
Witness coordinates in the workspace file's frame.</p>
<table>
<tr><th>quantity</th><th>region</th><th>bracket</th><th>gap</th><th>method{{ mark("quantities.*.method") }}</th><th>boxes{{ mark("quantities.*.boxes") }}</th><th>time{{ mark("quantities.*.seconds") }}</th><th>status{{ mark("quantities.*.status") }}</th><th>witness</th></tr>
{% for q in r.quantities %}
<tr><td><code>{{ q.display_name }}</code><br><span class="note">{{ q.kind }}; sound: {{ q.sound_side }}</span></td>
<td>{{ q.region }}</td><td class="num">{{ q.bracket_text }}{% if q.clamp %}<br><span class="note">{{ q.clamp }}</span>{% endif %}</td><td class="num">{{ q.gap_text }}</td>
<td>{{ q.method }}</td><td class="num">{{ q.boxes }}</td><td class="num">{{ fmt_seconds(q.seconds) }}</td><td>{{ q.status_label }}</td>
<td class="small">{% if q.witness %}{{ q.witness.text(r.robot_names) }}{% else %}—{% endif %}</td></tr>
{% endfor %}
</table>
<p class="note">Expressions{{ mark("quantities.*.expression") }}: {% for q in r.quantities %}<code>{{ q.display_name }}</code>: {{ q.expression }}{% if q.message %} ({{ q.message }}){% endif %}{% if not loop.last %}; {% endif %}{% endfor %}.</p>
</section>

<section id="conditions">
<h2>5. Conditions</h2>
{% for c in r.conditions %}
<h3 id="cond-{{ c.key }}">{{ c.text.title }} ({{ c.text.equations }}) {{ verdict(c.verdict) }}</h3>
<p>{{ c.text.statement }}</p>
{% for f in c.text.formulas %}<div class="formula">{{ f }}</div>
{% endfor %}
{% if c.values %}
<table>
<tr><th>value</th><th>bracket / value</th><th>how it is computed{{ mark("conditions.*.*.formula") }}</th><th>from</th></tr>
{% for v in c.values %}<tr><td>{{ v.label }}</td><td class="num">{{ v.text }}</td><td>{{ v.formula }}</td><td class="mono">{{ v.inputs | join(", ") }}</td></tr>
{% endfor %}</table>
{% endif %}
{% if c.validity %}
<table>
<tr><th>assumption</th><th>statement{{ mark("conditions.validity.entries.*.statement/method/detail") }}</th><th>verdict</th><th>method{{ mark("conditions.validity.entries.*.statement/method/detail") }}</th><th>detail{{ mark("conditions.validity.entries.*.statement/method/detail") }}</th></tr>
{% for e in c.validity %}<tr><td class="mono">{{ e.name }}</td><td>{{ e.statement }}</td><td>{{ verdict(e.verdict) }}</td><td>{{ e.method }}</td>
<td>{{ e.detail }}{% if e.witness %}<br><span class="note">witness: {{ e.witness.text(r.robot_names) }}</span>{% endif %}</td></tr>
{% endfor %}</table>
{% endif %}
{% if c.table %}
<table>
<tr>{% for h in c.table[0] %}<th>{{ h }}</th>{% endfor %}</tr>
{% for row in c.table[1:] %}<tr>{% for v in row %}<td{% if loop.index in (3, 4) %} class="num"{% endif %}>{{ v }}</td>{% endfor %}</tr>
{% endfor %}</table>
{% endif %}
{% if c.key == "navigation" %}{{ fig("nf-critical") }}{% endif %}
{% if c.note %}<p class="note">Note{{ mark("conditions.*.note") }}: {{ c.note }}</p>{% endif %}
{% set fs = r.findings_of(c.key) %}{% if fs %}<p class="note">Findings: {% for f in fs %}<a href="#finding-{{ f.index }}">finding {{ f.index }}</a> ({{ f.kind }}){% if not loop.last %}, {% endif %}{% endfor %}.</p>{% endif %}
{% endfor %}
</section>

<section id="findings">
<h2>6. Findings</h2>
{% if not r.findings %}<p>No findings: no printed claim was contradicted by a computed result.</p>{% endif %}
{% for f in r.findings %}
<div class="finding" id="finding-{{ f.index }}">
<h3>Finding {{ f.index }}: <code>{{ f.kind }}</code>{% if f.condition %} <span class="note">(<a href="#cond-{{ f.condition }}">{{ condition_title(f.condition) }}</a>)</span>{% endif %}</h3>
<p>{{ f.text }}</p>
{% if f.quantities %}<p class="note">Quantities: {{ f.quantities | join(", ") }}</p>{% endif %}
{% if f.witness %}<p class="note">Witness: {{ f.witness.text(r.robot_names) }}</p>{% endif %}
{{ fig("finding-" ~ f.index) }}
</div>
{% endfor %}
</section>

{% if r.simulation %}{% set s = r.simulation %}
<section id="simulation">
<h2>7. Simulation cross-check</h2>
<p class="note">A simulation is evidence, not proof: a finite run can refute a claim with a witness
(a collision, a spurious minimum) but cannot confirm an asymptotic one.</p>
{% if s.settings %}<table class="facts">{% for k, v in s.settings %}<tr><th>{{ k }}</th><td>{{ v }}</td></tr>{% endfor %}</table>{% endif %}
{{ fig("trajectories") }}
{% if s.summary %}<h3>Statistics</h3>
<table class="facts">{% for k, v in s.summary %}<tr><th>{{ k }}</th><td class="num">{{ v }}</td></tr>{% endfor %}</table>{% endif %}
<h3>Certified against empirical κ</h3>
<table>
<tr><th>quantity</th><th>value</th><th>meaning</th></tr>
{% for k, v, m in kappa_rows %}<tr><td>{{ k }}</td><td class="num">{{ v }}</td><td>{{ m }}</td></tr>{% endfor %}
</table>
{% if s.cross_check %}{% set cc = s.cross_check %}
<h3>Claims checked</h3>
<table><tr><th>claim</th><th>status</th></tr>{% for k, v in cc.claims %}<tr><td>{{ k }}</td><td>{{ v }}</td></tr>{% endfor %}</table>
<p>{% if cc.consistent %}No claimed statement was refuted by a run.{% else %}<b>A claimed statement was refuted by a run</b> (see below).{% endif %}
{% if cc.regions %} Starts by region: {% for k, v in cc.regions %}{{ k }} {{ v }}{% if not loop.last %}, {% endif %}{% endfor %}.{% endif %}</p>
{% if cc.contradictions %}<table><tr><th>run</th><th>kind</th><th>claim</th><th>strength</th><th>start region</th><th>detail</th></tr>
{% for c in cc.contradictions[:30] %}<tr><td class="num">{{ c.run }}</td><td>{{ c.kind }}</td><td>{{ c.claim }} ({{ c.claim_status }})</td><td>{{ c.strength }}</td><td>{{ c.start_region }}</td><td>{{ c.detail }}</td></tr>{% endfor %}
</table>{% if cc.contradictions | length > 30 %}<p class="note">{{ cc.contradictions | length - 30 }} more not shown.</p>{% endif %}{% endif %}
{% endif %}
{% if s.runs %}<h3>Runs</h3>
<table><tr><th>run</th><th>outcome</th><th>reached F_d</th><th>time to F_d (s)</th><th>final J</th><th>stuck</th><th>smallest clearance (m)</th></tr>
{% for u in s.runs[:20] %}<tr><td class="num">{{ u.index }}</td><td>{{ u.outcome }}{% if u.collision_pair %} ({{ u.collision_pair }}){% endif %}</td><td>{{ u.reached_Fd }}</td><td class="num">{{ fmt_point(u.time_to_Fd) }}</td><td class="num">{{ fmt_point(u.final_J) }}</td><td>{{ u.stuck }}</td><td class="num">{{ fmt_point(u.min_clearance) }}</td></tr>{% endfor %}
</table>{% if s.runs | length > 20 %}<p class="note">{{ s.runs | length - 20 }} more runs not shown.</p>{% endif %}{% endif %}
</section>
{% endif %}

{% if r.sweep %}
<section id="sweeps">
<h2>8. Sweeps</h2>
{{ fig("sweep-T") }}
{{ fig("sweep-S", narrow=True) }}
<table><tr><th>δ</th><th>ε</th><th>κ</th><th>T</th><th>log10 S</th><th>verdict</th></tr>
{% for w in r.sweep.rows %}<tr><td class="num">{{ fmt_point(w.delta) }}</td><td class="num">{{ fmt_point(w.epsilon) }}</td><td class="num">{{ fmt_point(w.kappa) }}</td>
<td class="num">{% if w.T %}{{ fmt_bracket(*w.T) }}{% else %}—{% endif %}</td><td class="num">{% if w.log10_S %}{{ fmt_bracket(*w.log10_S) }}{% else %}—{% endif %}</td><td>{% if w.verdict %}{{ verdict(w.verdict) }}{% endif %}</td></tr>
{% endfor %}</table>
</section>
{% endif %}

<section id="provenance">
<h2>{% if r.simulation and r.sweep %}9{% elif r.simulation or r.sweep %}8{% else %}7{% endif %}. Provenance{{ mark("provenance") }}</h2>
<p>Re-check this certificate independently (the checker's own arb code, python-flint balls and
exact end-point intervals, on the same SymPy model; none of the engine's code), with the path of the
<code>certificate.json</code> this report renders (its SHA-256 is below):</p>
<pre class="cmd">{{ r.provenance.command }}</pre>
<p class="note">FOLDER: the folder of this report; <code>canav certify --out</code> writes the certificate and its reports there.</p>
<p class="unchecked">{{ mark("provenance") }} Metadata: the checker does not re-check these fields
(listed as unchecked: {{ r.unchecked | join(", ") }}); marked {{ mark("provenance") }} where the report shows them.</p>
<table class="facts">
{% if certificate_sha256 %}<tr><th>certificate SHA-256</th><td class="mono">{{ certificate_sha256 }}</td></tr>{% endif %}
{% for k, v in r.provenance.items %}<tr><th>{{ k }}</th><td class="mono">{{ v }}</td></tr>{% endfor %}
{% for k, v in r.provenance.dependencies %}<tr><th>{{ k }}</th><td class="mono">{{ v }}</td></tr>{% endfor %}
{% for k, v in r.provenance.budgets %}<tr><th>budget: {{ k }}</th><td class="mono">{{ v }}</td></tr>{% endfor %}
{% if r.provenance.total_seconds is not none %}<tr><th>total time</th><td class="mono">{{ fmt_seconds(r.provenance.total_seconds) }}</td></tr>{% endif %}
</table>
{% if r.provenance.timings %}<table><tr><th>step</th><th>time</th></tr>
{% for k, v in r.provenance.timings %}<tr><td class="mono">{{ k }}</td><td class="num">{{ fmt_seconds(v) }}</td></tr>{% endfor %}</table>{% endif %}
</section>
</main>
</body>
</html>
"""
