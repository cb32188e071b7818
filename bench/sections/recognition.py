"""docs/recognition.md (and the calibration step of docs/workflow.md): the figures of the
recognition benchmarks (bench/recognition_photos.py, recognition_videos.py with and without --stills,
recognition_sessions.py) and of avatar_sessions, as run_all left them in bench/summary.json.

Block ``recognition``: the table of protocols and figures. Inline figures: the photo modes of ``analyze``
(``recognition_photo_modes``), the test-time augmentation on the held-out half and its cost
(``recognition_tta_test``, ``recognition_tta_cost``), how often the calibration report matched the held-out
test (``recognition_report_match``), the avatar renders within one session (``workflow_calibration_renders``)
and the expression network's cost in a calibration (``workflow_network_cost``).
"""

from __future__ import annotations

from .format import Missing, command, value

PHOTOS, VIDEOS, STILLS, SESSIONS = ("recognition_photos", "recognition_videos", "recognition_videos_stills",
                                    "recognition_sessions")
CLASSES = ("neutral", "happy", "angry", "surprised", "sad")
#: recognition_photos' test-time options (figure key -> how the docs name it); the script's order
OPTIONS = {"one_crop": "one crop", "mirror": "mirror", "scales_3": "crop scales 1.0/1.1/1.2",
           "mirror_scales_3": "mirror + crop scales 1.0/1.1/1.2", "mirror_scales_2": "mirror + crop scales 1.0/1.2",
           "eye_side_20": "eye-aligned, side 2.0", "eye_side_24": "eye-aligned, side 2.4",
           "eye_side_28": "eye-aligned, side 2.8"}
VIDEO_NAMES = ("smile_neutral", "sad_to_happy")          # the figures' prefixes
#: recognition_videos' wizard-sized draws per video
DRAWS = 25
SPLITS = ("blocks", "halves", *(f"small_{k}" for k in range(DRAWS)))
#: the bound a per-user calibration should reach on the sample videos
BOUND = 0.95
#: recognition_sessions' moved cameras (figure keys)
CAMERAS = ("camera_up", "camera_down", "camera_left", "camera_right")
#: a calibration's report "matches" a held-out test within this
MATCH = 0.05


def three(x: float) -> str:
    return f"{x:.3f}"


def two(x: float) -> str:
    return f"{x:.2f}"


def chosen_on_dev(results: dict) -> str:
    """The option recognition_photos chose: the best on the dev half (as the script chooses)."""
    return max(OPTIONS, key=lambda k: value(results, PHOTOS, f"network_{k}_dev"))


def _photo(results, option, subset) -> float:
    return value(results, PHOTOS, f"network_{option}_{subset}")


def _pairs(results: dict, bench: str, video: str) -> list[tuple[float, float]]:
    """(report, held-out) of each split of one video, in SPLITS order."""
    return [(value(results, bench, f"{video}_{s}_report"), value(results, bench, f"{video}_{s}_heldout"))
            for s in SPLITS]


def _per_user(results: dict, bench: str, video: str) -> str:
    """Report / held-out of blocks and halves, then the draws summarised: the least and mean held-out, how many
    fall below BOUND, and in how many the report matched the held-out test within MATCH."""
    pairs = _pairs(results, bench, video)
    (block_r, block_h), (half_r, half_h), draws = pairs[0], pairs[1], pairs[2:]
    held = [h for _, h in draws]
    least = three(min(held))
    matched = sum(abs(r - h) <= MATCH for r, h in draws)
    return (f"blocks {three(block_r)} / {three(block_h)}, halves {three(half_r)} / {three(half_h)}; "
            f"{len(draws)} draws: held-out least {f'**{least}**' if min(held) < BOUND else least}, mean "
            f"{three(sum(held) / len(held))}, {sum(h < BOUND for h in held)} below {BOUND}; report within {MATCH} "
            f"of held-out in {matched} of {len(draws)}")


def _geometry_alone(results: dict) -> str:
    """recognition_videos' summary of the draws calibrated on the geometry alone, per video."""
    def one(video):
        f = lambda k: value(results, VIDEOS, f"{video}_geometry_draws_{k}")   # noqa: E731
        return (f"{video} least {three(f('least_heldout'))}, mean {three(f('mean_heldout'))}, "
                f"{f('below_bound'):.0f} below {BOUND}, report off by > {MATCH} in {f('report_off'):.0f}")
    return "; ".join(one(v) for v in VIDEO_NAMES)


def _row(what: str, text: str, *benches: str, results: dict) -> str:
    return f"| {what} | {text} | {', '.join(command(results, b) for b in benches)} |"


def _rows(results: dict) -> list[tuple[str, callable, tuple]]:
    """(what the protocol includes, a function giving the figure's text, its benchmarks), one per table row."""
    r = results
    best = lambda: chosen_on_dev(r)          # noqa: E731

    def person_independent():
        recalls = ", ".join(f"{c} {two(value(r, PHOTOS, f'network_one_crop_muxspace_recall_{c}'))}" for c in CLASSES)
        return (f"**{three(_photo(r, 'one_crop', 'muxspace'))}** all; dev half {three(_photo(r, 'one_crop', 'dev'))}, "
                f"**test half {three(_photo(r, 'one_crop', 'test'))}**; per class {recalls}")

    def tta():
        k = best()
        mirror = " / ".join(three(_photo(r, "mirror", s)) for s in ("dev", "test", "all"))
        return (f"{OPTIONS[k]}: " + " / ".join(three(_photo(r, k, s)) for s in ("dev", "test", "all"))
                + f" (mirror alone {mirror})")

    def stacked():
        return (f"{three(value(r, PHOTOS, 'stacked_one_crop_muxspace'))} muxspace, "
                f"{three(value(r, PHOTOS, 'stacked_one_crop_test'))} test half")

    def eyes():
        return ", ".join(f"{three(_photo(r, k, 'dev'))} / {three(_photo(r, k, 'test'))}"
                         for k in ("eye_side_20", "eye_side_24", "eye_side_28"))

    def sessions():
        def pair(video, light):
            return (f"{three(value(r, SESSIONS, f'{video}_{light}_adapt_off'))} / "
                    f"{three(value(r, SESSIONS, f'{video}_{light}_adapt_on'))}")
        texts = {v: (pair(v, "another_light"), pair(v, "same_light")) for v in VIDEO_NAMES}
        adapted = ", ".join(f"{v} {value(r, SESSIONS, f'{v}_another_light_adapted_frames'):.0f}" for v in VIDEO_NAMES)
        if len(set(texts.values())) == 1:
            other, same = next(iter(texts.values()))
            text = f"{other} on both videos (same light {same})"
        else:
            text = "; ".join(f"{v} {o} (same light {s})" for v, (o, s) in texts.items())
        cameras = {(v, c): pair(v, c) for v in VIDEO_NAMES for c in CAMERAS}
        if len(set(cameras.values())) == 1:
            moved = (f"a camera turned 15 deg up or down, 20 deg to either side: {next(iter(cameras.values()))} in "
                     "all four on both videos")
        else:
            moved = "moved cameras: " + ", ".join(f"{v} {c.replace('_', ' ')} {t}" for (v, c), t in cameras.items())
        return (text + f"; {moved}; frames that adapted the neutral, relit: {adapted} (its calibration has no "
                "neutral class)")

    return [
        ("person-independent, the shipped network on 197 in-the-wild photos of ~190 people, stills mode (nothing "
         "fitted on them: leave-all-subjects-out; only the crop scale was once chosen on the *dev* half of the "
         "subjects)", person_independent, (PHOTOS,)),
        ("person-independent, posed photos (faceapi + pyfeat, 8 people, 5 classes)",
         lambda: f"**{two(_photo(r, 'one_crop', 'posed'))}**", (PHOTOS,)),
        ("person-independent, posed video (smile_neutral) / crying-to-laughing, raw per frame",
         lambda: f"**{three(value(r, VIDEOS, 'smile_neutral_network_raw'))}** / "
                 f"{three(value(r, VIDEOS, 'sad_to_happy_network_raw'))}", (VIDEOS,)),
        ("test-time augmentation, the option best on the dev half: dev / test / all photos (muxspace and posed)",
         tta, (PHOTOS,)),
        ("network + geometry, logistic regression trained with 5 subject-disjoint folds (reference, not shipped: "
         "the photos are test data)", stacked, (PHOTOS,)),
        ("alignment by the eyes instead of the landmarks' extent (eye line level, side 2.0 / 2.4 / 2.8 eye spans): "
         "dev / test", eyes, (PHOTOS,)),
        ("per user, smile_neutral, calibrated as by default (geometry and network): report / held-out test, "
         f"alternate 12-frame blocks (the blocks are the takes), halves, {DRAWS} wizard-sized draws (2 takes x 6 "
         "frames per class)", lambda: _per_user(r, VIDEOS, "smile_neutral"), (VIDEOS,)),
        (f"per user, sad_to_happy, as by default: report / held-out, blocks, halves, {DRAWS} wizard-sized draws",
         lambda: _per_user(r, VIDEOS, "sad_to_happy"), (VIDEOS,)),
        (f"... the same {DRAWS} draws calibrated on the geometry alone (`calibrate --geometry-only`)",
         lambda: _geometry_alone(r), (VIDEOS,)),
        ("per user on photos of one person: every frame of each video read as a photo (a fresh detection each, as "
         "`calibrate` reads a folder), the same splits: report / held-out",
         lambda: f"smile {_per_user(r, STILLS, 'smile_neutral')}; sad_to_happy {_per_user(r, STILLS, 'sad_to_happy')}",
         (STILLS,)),
        ("cross-session stand-in (the videos relit: darker, warm, side light; or seen by a moved camera), calibrated "
         "as by default on the recording, odd blocks, adaptation off / on", sessions, (SESSIONS,)),
    ]


def recognition(results: dict) -> list[str]:
    """The table: one row per protocol; a row whose figures are missing says so."""
    lines = ["| protocol | figure (balanced accuracy) | command |", "|---|---|---|"]
    for what, make, benches in _rows(results):
        try:
            text = make()
        except Missing as exc:
            text = f"not in this run ({exc.args[0]} missing)"
        lines.append(_row(what, text, *benches, results=results))
    return lines


def _inline(make):
    """An inline renderer that says which figure is missing instead of failing the whole document."""
    def render(results: dict) -> str:
        try:
            return make(results)
        except Missing as exc:
            return f"(not in this run: {exc.args[0]} missing)"
    return render


def photo_modes(r: dict) -> str:
    return (f"balanced {two(value(r, PHOTOS, 'analyze_sequence_label'))} filtered, "
            f"{two(value(r, PHOTOS, 'analyze_sequence_raw_label'))} raw with tracking, "
            f"**{two(value(r, PHOTOS, 'analyze_stills_label'))}** as stills")


def tta_test(r: dict) -> str:
    k = chosen_on_dev(r)
    return f"{three(_photo(r, 'one_crop', 'test'))} -> {three(_photo(r, k, 'test'))}"


def tta_cost(r: dict) -> str:
    """The cost of one more crop and forward pass of the network: bench/speed.py's pinned figure."""
    return f"{value(r, 'speed', 'network_ms'):.1f} ms each on one core, `speed`'s crop and forward pass"


def report_match(r: dict) -> str:
    """How many splits' reports matched their held-out test within MATCH, tracked and read as photos, and
    the exceptions (tracked)."""
    counts, misses = {}, []
    for bench in (VIDEOS, STILLS):
        pairs = [(v, s, *p) for v in VIDEO_NAMES for s, p in zip(SPLITS, _pairs(r, bench, v))]
        counts[bench] = (sum(abs(a - b) <= MATCH for *_, a, b in pairs), len(pairs))
        if bench == VIDEOS:
            misses = [(v, s, a, b) for v, s, a, b in pairs if abs(a - b) > MATCH]
    text = (f"{counts[VIDEOS][0]} of {counts[VIDEOS][1]} splits tracked ({counts[STILLS][0]} of "
            f"{counts[STILLS][1]} read as photos)")
    if misses:
        text += "; the exception" + ("s: " if len(misses) > 1 else ": ") + ", ".join(
            f"{v} {s.replace('small_', 'wizard-sized draw ')}, report {three(a)}, held-out {three(b)}"
            for v, s, a, b in misses)
    return text


def calibration_renders(r: dict) -> str:
    return three(value(r, "avatar_sessions", "seed0_alternate"))


def network_cost(r: dict) -> str:
    extra = value(r, "speed", "calibrated_with_network_ms") - value(r, "speed", "calibrated_ms")
    return f"{extra:.0f} ms"


BLOCKS = {"recognition": recognition}
INLINE = {"recognition_photo_modes": _inline(photo_modes), "recognition_tta_test": _inline(tta_test),
          "recognition_tta_cost": _inline(tta_cost), "recognition_report_match": _inline(report_match),
          "workflow_calibration_renders": _inline(calibration_renders),
          "workflow_network_cost": _inline(network_cost)}
