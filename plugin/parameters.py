"""The ``art`` sampler's parameters, documented once.

Each entry is one cell of the sampler's parameter table, Mitsuba style: the class
docstring (:class:`~mitsuba_art.sampler.ARTSampler`), the README's table and
``docs/reference/sampler.md`` are generated from :data:`PARAMETERS`
(:func:`markdown_table`, :func:`rst_table`), and ``tests/test_docs.py`` checks that they
agree.  The constructions and the argument that every sample is uniform are in
``docs/reference/sampler.md``.

>>> [p.name for p in PARAMETERS][:3]
['sample_count', 'seed', 'table']
>>> max(len(p.text.split()) for p in PARAMETERS) <= 30
True
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Parameter", "PARAMETERS", "markdown_table", "rst_table", "update_readme", "README_MARKERS"]


class Parameter(NamedTuple):
    name: str     #: the XML name (two names share a row: ``film_width, film_height``)
    type: str     #: ``int`` or ``string``
    text: str     #: at most about 30 words, default included


PARAMETERS: tuple[Parameter, ...] = (
    Parameter("sample_count", "int", "Pixel samples per pixel, any count (default: 4)."),
    Parameter("seed", "int", "Seed offset (default: 0); the same seed gives the same samples, bit for bit."),
    Parameter("table", "string", "A shipped table (``art_core.tables()``; default: the first) or a table file. "
              "``multiclass`` defaults to the shipped table with ``sample_count`` classes."),
    Parameter("mode", "string", "``progressive`` (default): each (pixel, dimension) its own ART sequence; "
              "``tiled`` (§5.1): a pixel's light samples from an i x i lattice window; ``multiclass`` (Fig. 5e): "
              "sample j takes one class."),
    Parameter("light_samples", "int", "k, the ``direct`` integrator's ``emitter_samples`` (a square in the tiled "
              "modes); 0 = auto (default): ``load_file``/``check_scene`` take it from the scene."),
    Parameter("light_dimension", "int", "First dimension of the light group, 1 .. 4 (default: after the camera's "
              "own; ``check_scene`` fits it)."),
    Parameter("index_scramble", "string", "How pixel sample j picks its index: ``permute`` (default; a random "
              "permutation per pixel and dimension), ``xor`` (a digital shift of j) or ``none``."),
    Parameter("randomize", "string", "``owen`` (default): a digital shift below the uniform level, nested-scrambled "
              "from its third digit down; ``digits``: the shift alone; ``none``: the table's points (biased)."),
    Parameter("projections", "string", "``auto`` (default: ``nets`` while the precomputed sets fit), ``nets`` "
              "(every power-of-two prefix a (0, m, 2)-net), ``rooks`` (N-rooks) or ``table`` (the points as "
              "stored)."),
    Parameter("screen_space", "string", "``none`` (default); ``keys``: each pixel's set shifted by an optimized key "
              "texture (counts 1-64, powers of two); ``morton``: blocks of pixels share one sequence."),
    Parameter("film_width, film_height", "int", "The film's crop size, which ``screen_space`` needs; 0 = unset "
              "(default): ``load_file``/``check_scene`` set it and refuse one that is not the sensor's."),
    Parameter("samples_per_pass", "int", "The integrator's ``samples_per_pass`` when it renders in passes "
              "(default: ``sample_count``); ``load_file`` fits it."),
    Parameter("emitter_count", "int", "Emitters the integrator picks from with the light sample's x; 0 = auto "
              "(default): the scene's. With several, the group's x offsets form a lattice."),
)

#: Where the README's generated parameter table lies.
README_MARKERS = ("<!-- parameters:begin -->", "<!-- parameters:end -->")


def markdown_table() -> str:
    """The parameter table in Markdown (the README's)."""
    def md(text: str) -> str:
        return text.replace("``", "`")
    rows = [f"| {', '.join(f'`{n.strip()}`' for n in p.name.split(','))} | {p.type} | {md(p.text)} |"
            for p in PARAMETERS]
    return "\n".join(["| Parameter | Type | Description |", "|---|---|---|", *rows])


def rst_table(indent: str = "    ") -> str:
    """The parameter table as Mitsuba's ``pluginparameters`` directive (the class docstring's)."""
    lines = [f"{indent}.. pluginparameters::", ""]
    for p in PARAMETERS:
        lines += [f"{indent} * - {p.name}", f"{indent}   - |{p.type}|", f"{indent}   - {p.text}"]
    return "\n".join(lines)


def update_readme(readme) -> bool:
    """Write :func:`markdown_table` between :data:`README_MARKERS` of ``readme`` (a path);
    True if the file changed.  ``python -c "import mitsuba_art.parameters as p;
    p.update_readme('README.md')"`` after editing :data:`PARAMETERS`."""
    from pathlib import Path
    path = Path(readme)
    text = path.read_text()
    begin, end = README_MARKERS
    if begin not in text or end not in text:
        raise ValueError(f"readme {str(path)!r} has no {begin} ... {end} section")
    head, rest = text.split(begin, 1)
    new = f"{head}{begin}\n{markdown_table()}\n{end}{rest.split(end, 1)[1]}"
    if new != text:
        path.write_text(new)
    return new != text
