"""The self-contained report in a real browser (headless Chromium, no network): no console errors,
the per-trial viewer shows a trial's image, FACTs, every attempt and the outcome, the filters work,
and a screenshot is not blank. Skipped where Debian's ``chromium`` is not installed."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import pytest

from agrilogic.eval.metrics.breakdown import outcome_of
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.report.writer import write_report

RUN = Path(__file__).resolve().parents[1] / "fixtures" / "run"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")

#: Installed first in <head>: every uncaught error, failed resource and console.error is kept.
HOOK = ("<script>window.__errors=[];window.addEventListener('error',function(e){window.__errors.push("
        "String(e.message||(e.target&&(e.target.src||e.target.tagName))||e.type));},true);"
        "(function(){var c=console.error;console.error=function(){window.__errors.push("
        "Array.prototype.join.call(arguments,' '));c.apply(console,arguments);};})();</script>")
#: Run at load: open trials, read what the viewer shows, drive the filters, write the findings into the DOM.
CHECK = """<script>window.addEventListener('load',function(){var X=%s,out={errors:window.__errors};
function sec(id){return document.getElementById('trial-'+id);}
function shown(box){return Array.prototype.filter.call(box.querySelectorAll('.trial'),function(e){return !e.hidden;})
 .map(function(e){return e.id;});}
var t=sec(X.image_trial);t.open=true;var img=t.querySelector('img');
out.image=img?[img.complete,img.naturalWidth,img.naturalHeight]:null;
out.facts=t.textContent.indexOf('Relation FACTs')>=0;out.outcome={};out.attempts={};
X.trials.forEach(function(id){var s=sec(id);out.attempts[id]=Array.prototype.filter.call(s.querySelectorAll('summary'),
 function(m){return m.textContent.indexOf('attempt ')===0;}).length;
 out.outcome[id]=(s.textContent.match(/Outcome: ([a-z_]+)/)||[])[1];});
var box=t.parentNode,sel=box.querySelector('[data-filter=outcome]'),q=box.querySelector('[data-filter=text]');
out.by_outcome={};X.outcomes.forEach(function(o){sel.value=o;sel.dispatchEvent(new Event('change'));
 out.by_outcome[o]=[shown(box).length,box.querySelector('.filter-count').textContent];});
sel.value='';sel.dispatchEvent(new Event('change'));q.value=X.search;q.dispatchEvent(new Event('input'));
out.search=shown(box);q.value='';q.dispatchEvent(new Event('input'));out.all=shown(box).length;
out.resources=performance.getEntriesByType('resource').map(function(e){return e.name;})
 .filter(function(n){return n.indexOf('data:')!==0;});
var pre=document.createElement('pre');pre.id='selfcheck';pre.textContent=JSON.stringify(out);
document.body.appendChild(pre);});</script>"""


def chromium(tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Headless Chromium with the network cut off (a bogus proxy, every host unresolvable)."""
    assert CHROMIUM is not None
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
             "--disable-background-networking", "--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND",
             f"--user-data-dir={tmp / 'profile'}", "--virtual-time-budget=5000"]
    return subprocess.run([CHROMIUM, *flags, *args], capture_output=True, text=True, timeout=120, check=False)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report")
    log = load_campaign(RUN / "trials.jsonl")
    return write_report(log.records, out, "fixture run", raw=log.raw, run_dir=RUN, plots=True).html


def _expected() -> dict[str, object]:
    log = load_campaign(RUN / "trials.jsonl")
    return {"trials": [t.trial_id for t in log.records], "image_trial": "t1", "search": "unknown_object",
            "outcomes": sorted({outcome_of(t) for t in log.records}),
            "attempts": {t.trial_id: len(r["attempts"]) for t, r in zip(log.records, log.raw, strict=True)},
            "outcome": {t.trial_id: outcome_of(t) for t in log.records},
            "by_outcome": Counter(outcome_of(t) for t in log.records),
            "matches": sorted(f"trial-{t.trial_id}" for t, r in zip(log.records, log.raw, strict=True)
                              if "unknown_object" in json.dumps(r))}


def self_check(page: Path, tmp: Path, extra: str = "") -> dict[str, object]:
    html = page.read_text(encoding="utf-8")
    exp = _expected()
    html = html.replace("<head>", "<head>" + HOOK, 1).replace(
        "</body>", extra + CHECK % json.dumps({k: exp[k] for k in ("trials", "image_trial", "search", "outcomes")})
        + "</body>", 1)
    probe = tmp / "probe.html"
    probe.write_text(html, encoding="utf-8")
    done = chromium(tmp, "--dump-dom", probe.as_uri())
    found = re.search(r'<pre id="selfcheck">(.*?)</pre>', done.stdout, re.S)
    assert found, f"no self-check in the dumped DOM (exit {done.returncode}): {done.stderr[-500:]}"
    result: dict[str, object] = json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&")
                                           .replace("&lt;", "<").replace("&gt;", ">"))
    return result


def test_the_viewer_and_filters_work_offline_without_errors(page: Path, tmp_path: Path) -> None:
    html = page.read_text(encoding="utf-8")
    assert not re.search(r'(src|href)="(https?:)?//', html)  # nothing to fetch
    got, exp = self_check(page, tmp_path), _expected()
    assert got["errors"] == [] and got["resources"] == []
    image = got["image"]
    assert isinstance(image, list) and image[0] is True and image[1] > 0 and image[2] > 0  # decoded
    assert got["facts"] is True
    assert got["attempts"] == exp["attempts"] and got["outcome"] == exp["outcome"]  # every attempt, each outcome
    counts = exp["by_outcome"]
    assert isinstance(counts, Counter)
    total = sum(counts.values())
    assert got["by_outcome"] == {o: [n, f"{n} of {total} trials shown"] for o, n in counts.items()}
    assert sorted(got["search"]) == exp["matches"] and got["all"] == total  # type: ignore[call-overload]


def test_the_check_catches_a_console_error(page: Path, tmp_path: Path) -> None:
    got = self_check(page, tmp_path, extra="<script>console.error('deliberate');</script>")
    assert got["errors"] == ["deliberate"]


def _uniform(png: Path) -> bool:
    from PIL import Image

    with Image.open(png) as im:
        lo, hi = im.convert("L").getextrema()
        colours = im.convert("RGB").getcolors(maxcolors=1_000_000) or []
    return lo == hi or len(colours) < 8


def test_a_screenshot_is_not_blank(page: Path, tmp_path: Path) -> None:
    shot = tmp_path / "report.png"
    done = chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,1600", "--hide-scrollbars", page.as_uri())
    assert shot.is_file(), done.stderr[-500:]
    assert not _uniform(shot)
    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body></body></html>")
    empty = tmp_path / "blank.png"
    chromium(tmp_path, f"--screenshot={empty}", "--window-size=1280,1600", blank.as_uri())
    assert empty.is_file() and _uniform(empty)  # the check does fail on a blank page
