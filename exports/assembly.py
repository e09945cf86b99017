"""The assembly sheet: ``assembly.html`` (printable, no web resources), ``assembly.pdf``
and the picture they show, ``assembly/views.png``.

The picture shows the robot from its four sides and from above (rasterised by
:mod:`exports.raster`, shaded as ``preview.png``), every part numbered with its
mounting step; the table lists the parts in mounting order (:mod:`exports.mounting`) with
each organ's face, its position in mm from the head centre, its orientation (the
blueprint's extrinsic x-y-z angles, in degrees) and the fasteners its mount takes. Given
the robot's GLB (``robot.glb``), the HTML page also shows the robot in 3D, turned with the
mouse: its one script is :mod:`exports.viewer`'s, inline, with the robot's data, so the
page works offline (left out when printed).
"""

from __future__ import annotations

import html
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from fpdf import FPDF, image_parsing
from fpdf.enums import XPos, YPos
from PIL import Image, ImageDraw
from scipy.spatial.transform import Rotation

from are_design.catalogue import Catalogue
from are_design.design import Design
from are_design.robot_model import RobotModel
from are_design.tuples import float3
from exports.blueprint import EULER, head_centre
from exports.bom import FASTENERS, BillOfMaterials
from exports.files import atomic_write, write_png, write_text_atomic
from exports.mounting import HEAD, MountingPlan
from exports.raster import Triangles, font, render_views
from exports.viewer import viewer_html

VIEWS = (("from -y", -90.0, 0.0), ("from +x", 0.0, 0.0), ("from +y", 90.0, 0.0),
         ("from -x", 180.0, 0.0), ("from above", -90.0, 89.99))
"""(title, azimuth, elevation) of each view, degrees; "above" has +x right, +y up."""
FACES = {(1, 0): "+x", (-1, 0): "-x", (0, 1): "+y", (0, -1): "-y"}
PAGE_MARGIN = 8.0
"""Margin of the PDF page, mm."""
PDF_DATE = datetime(1980, 1, 1, tzinfo=UTC)
"""The creation date the PDF carries (fpdf2 would write the time of writing, and derive
the file's ID from it): a fixed one, so that an export is the same bytes every time, as
the 3MF's zip times are."""
VIEWS_PNG = "assembly/views.png"


@dataclass(frozen=True)
class SheetRow:
    """One part of the table, in mounting order (lengths mm, angles degrees)."""

    step: int
    part: str
    type: str
    face: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float]
    fasteners: str
    after: tuple[int, ...]


def sheet_rows(model: RobotModel, design: Design, plan: MountingPlan, *,
               catalogue: Catalogue | None = None) -> list[SheetRow]:
    """The table of the sheet: every part in mounting order.

    Args:
        model: the robot (organ names and poses).
        design: its design (organ slots).
        plan: its mounting plan.
        catalogue: the catalogue whose head box fixes the origin (default: shipped).

    Returns:
        one row per part; ``after`` holds the steps that must be done before it.
    """
    catalogue = catalogue or Catalogue.default()
    origin = head_centre(catalogue, design.voxel_size)
    poses = model.link_poses()
    fasteners = ", ".join(f"{n} x {name}" for name, n, _ in FASTENERS)
    rows = []
    for part in plan.order:
        after = tuple(sorted(plan.step(p) for p in plan.before[part]))
        if part == HEAD:
            rows.append(SheetRow(plan.step(part), "head", "head", "head column, on the floor",
                                 (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "none (sits in its column)",
                                 after))
            continue
        organ, organ_model = design.organs[part], model.organs[part]
        pose = poses[organ_model.links[0]]
        x, y, z = organ.voxel
        angles = np.degrees(Rotation.from_matrix(pose[:3, :3]).as_euler(EULER))
        rows.append(SheetRow(
            plan.step(part), organ_model.links[0].rsplit("_", 1)[0], organ.type,
            f"voxel ({x}, {y}, {z}), {FACES[organ.normal]} face",
            float3((pose[:3, 3] - origin) * 1000),
            float3(np.round(angles, 6) + 0.0), fasteners, after))
    return rows


def _label_points(model: RobotModel, plan: MountingPlan
                  ) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Where each part's number goes (robot frame) and its outward direction."""
    poses = model.link_poses()
    points = {}
    for part in plan.order:
        if part == HEAD:
            mesh = next(v.mesh for v in model.base.visuals if v.name == "head")
            points[part] = (mesh.bounds.mean(axis=0), np.zeros(3))
            continue
        organ = model.organs[part]
        corners = []
        for name in organ.links:
            link = model.link(name)
            pose = poses[name]
            for visual in link.visuals:
                corners.append(visual.mesh.bounds @ pose[:3, :3].T + pose[:3, 3])
        box = np.concatenate(corners)
        mount = poses[organ.links[0]]
        points[part] = ((box.min(axis=0) + box.max(axis=0)) / 2, mount[:3, 2])
    return points


def draw_views(model: RobotModel, plan: MountingPlan, *, width: int = 320,
               scene: Triangles | None = None) -> np.ndarray:
    """The five views at one scale, each part labelled with its mounting step: RGB pixels.

    The four side views are on the left (two rows), the view from above on the right; the
    views are rasterised by :func:`exports.raster.render_views`, the titles and numbers
    drawn with Pillow (matplotlib's axes would cost more than the pictures).

    Args:
        model: the robot.
        plan: its mounting plan (the numbers).
        width: pixels across the widest view.
        scene: ``Triangles.of(model)`` when the caller has it already; default: computed here.

    Returns:
        uint8 (h, w, 3).
    """
    views = render_views(model, [(azimuth, elevation) for _, azimuth, elevation in VIEWS],
                         width=width, scene=scene)
    head, gap, caption = 34, 12, 22
    cell_w = max(v.image.shape[1] for v in views[:4])
    cell_h = max(v.image.shape[0] for v in views[:4]) + caption
    top = views[4].image
    size = (2 * cell_w + top.shape[1] + 4 * gap,
            head + max(2 * cell_h + gap, top.shape[0] + caption))
    canvas = Image.new("RGB", size, "white")
    draw = ImageDraw.Draw(canvas)
    corners = [(gap + (k % 2) * (cell_w + gap), head + (k // 2) * (cell_h + gap))
               for k in range(4)] + [(2 * cell_w + 3 * gap, head)]
    heading = ("Numbers: mounting steps (see the table)" if plan.assemblable
               else plan.verdict())
    draw.text((size[0] / 2, 8), heading, fill="black" if plan.assemblable else "#b00020",
              font=font(14), anchor="mt")
    title_font, number_font = font(13), font(12, bold=True)
    points = _label_points(model, plan)
    for (title, _, elevation), view, (x0, y0) in zip(VIEWS, views, corners, strict=True):
        w = view.image.shape[1]
        left = x0 + (cell_w - w) // 2 if elevation < 45 else x0
        draw.text((left + w / 2, y0 + 2), title, fill="black", font=title_font, anchor="mt")
        canvas.paste(Image.fromarray(view.image), (left, y0 + caption))
        scale = w / (view.extent[1] - view.extent[0])
        for part, (centre, outward) in points.items():
            if elevation < 45 and (part == HEAD or outward @ view.rotation[2] < -0.1):
                continue  # the far side's organs are numbered in the opposite view
            x, y = (centre @ view.rotation.T)[:2]
            px = left + (x - view.extent[0]) * scale
            py = y0 + caption + (view.extent[3] - y) * scale
            draw.ellipse((px - 9, py - 9, px + 9, py + 9), fill="#b00020", outline="white",
                         width=2)
            draw.text((px, py), str(plan.step(part)), fill="white", font=number_font,
                      anchor="mm")
    return np.asarray(canvas)


def _wrap(text: str, width: int) -> list[str]:
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return [*lines, line] if line else lines


def _table_cells(rows: list[SheetRow]) -> list[list[str]]:
    return [[str(r.step), r.part, r.face, " ".join(f"{v:.1f}" for v in r.position),
             " ".join(f"{v:g}" for v in r.orientation),
             ", ".join(map(str, r.after)) or "-", r.fasteners] for r in rows]


HEADER = ("step", "part", "face", "position x y z (mm)", "rx ry rz (deg)", "after steps",
          "fasteners")


def sheet_page(views: np.ndarray, rows: list[SheetRow], title: str, bom: BillOfMaterials
               ) -> FPDF:
    """The printable page (A4 portrait; a long table runs on to a second page): title,
    the views picture, the assembly verdict, the table of parts in mounting order, the
    steps and the bill of materials.

    Written with fpdf2 in the PDF core fonts (Helvetica, Courier: nothing to embed); the
    table is monospaced text. Text beyond what those fonts show (Latin-1) is written as
    ``?``.
    """
    pdf = FPDF(orientation="portrait", unit="mm", format="A4")
    pdf.set_creation_date(PDF_DATE)
    pdf.set_margins(PAGE_MARGIN, PAGE_MARGIN)
    pdf.set_auto_page_break(True, margin=PAGE_MARGIN)
    pdf.add_page()
    pdf.set_font("Helvetica", "B", 13)
    _lines(pdf, [title], 7.0, align="C")
    with _image_deflate_level(3):  # 0.6 of the default level's time, a third larger
        pdf.image(Image.fromarray(views[..., :3]), x=pdf.l_margin, w=pdf.epw)
    pdf.ln(2)
    ok = bom.assemblable
    pdf.set_font("Helvetica", "" if ok else "B", 9)
    pdf.set_text_color(*((0, 0, 0) if ok else (176, 0, 32)))
    _lines(pdf, _wrap(bom.assembly, 110), 4.0)
    pdf.set_text_color(0, 0, 0)
    pdf.ln(2)
    cells = [list(HEADER[:6])] + [row[:6] for row in _table_cells(rows)]
    widths = [max(len(c[i]) for c in cells) for i in range(6)]
    table = ["  ".join(c[i].ljust(widths[i]) for i in range(6)) for c in cells]
    table.insert(1, "-" * len(table[0]))
    table += ["", f"every organ mount: {rows[-1].fasteners if len(rows) > 1 else '-'}",
              "positions: face centre in mm from the head centre; angles: extrinsic x, y, z "
              "(as blueprint.csv)", "",
              "1. print chassis.stl (or chassis.3mf) as it is (+z up, no support)",
              "2. press two M3 heat-set inserts into the holes of every organ face",
              "3. mount the parts in the order of the table, each lowered from above,",
              "   and fix each organ's connector with two M3 screws", "",
              f"bill of materials ({bom.printer}, {bom.material}):"]
    table += [f"  {line.count:>3} x {line.part:<20} "
              + ("" if line.mass is None else f"{line.mass * 1000:8.1f} g") for line in bom.lines]
    table += [f"  total {bom.total_mass * 1000:.1f} g; chassis {bom.chassis.time / 3600:.1f} h "
              f"of printing, {bom.chassis.filament_length:.1f} m of filament "
              f"({bom.chassis.source})"]
    pdf.set_font("Courier", "", 7.5)
    _lines(pdf, table, 3.2)
    return pdf


@contextmanager
def _image_deflate_level(level: int) -> Iterator[None]:
    """fpdf2's deflate level for the images inserted meanwhile, then the one before.

    fpdf2 has this one setting for every document of the process
    (``fpdf.image_parsing.SETTINGS``); a document written meanwhile in another thread
    would get its images deflated at ``level`` too, the same pixels in other bytes.
    """
    before = image_parsing.SETTINGS.compression_level
    image_parsing.SETTINGS.compression_level = level
    try:
        yield
    finally:
        image_parsing.SETTINGS.compression_level = before


def _lines(pdf: FPDF, lines: list[str], height: float, *, align: str = "L") -> None:
    """Write lines of text one under the other (``height`` mm apart), in Latin-1."""
    for line in lines:
        text = line.encode("latin-1", "replace").decode("latin-1")
        pdf.cell(0, height, text, align=align, new_x=XPos.LMARGIN, new_y=YPos.NEXT)


def write_assembly_pdf(path: str | Path, page: FPDF) -> Path:
    """Write the page as ``assembly.pdf`` (atomically; checked to be a PDF)."""

    def check(temp: Path) -> None:
        if temp.read_bytes()[:5] != b"%PDF-":
            raise ValueError(f"{Path(path).name}: fpdf2 wrote no PDF")

    return atomic_write(path, lambda temp: temp.write_bytes(page.output()), check)


def write_assembly_html(path: str | Path, rows: list[SheetRow], bom: BillOfMaterials, *,
                        title: str, views: str, links: dict[str, str],
                        glb: bytes | None = None) -> Path:
    """``assembly.html``: one printable page, CSS inline, no web resources.

    Args:
        path: the file to write.
        rows: the table (:func:`sheet_rows`).
        bom: the bill of materials (its table and the assembly verdict).
        title: the page's title.
        views: the relative path of the views picture.
        links: relative file -> what it is, for the "files" list (only files that exist).
        glb: the robot as binary glTF (:func:`exports.glb.glb_bytes`): the page then shows
            it in 3D (:func:`exports.viewer.viewer_html`, its data and script inline; not
            printed); None: no 3D view, and no script.

    Returns:
        the written path.
    """
    esc = html.escape
    ok = bom.assemblable
    table = "\n".join(
        "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in cells) + "</tr>"
        for cells in _table_cells(rows))
    bom_rows = "\n".join(
        "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in (
            line.part, line.kind, str(line.count),
            "" if line.mass is None else f"{line.mass * 1000:.1f}", line.note)) + "</tr>"
        for line in bom.lines)
    files = "\n".join(f'<li><a href="{esc(href)}">{esc(href)}</a>: {esc(what)}</li>'
                      for href, what in links.items())
    view = "" if glb is None else (
        '<section class="view3d">\n<h2>The robot in 3D</h2>\n'
        + viewer_html([(title, glb)], element_id="robot-view") + "\n</section>")
    fastener_notes = "".join(f"<li>{n} x {esc(name)}: {esc(spec)}</li>"
                             for name, n, spec in FASTENERS)
    text = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{esc(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #111; }}
h1 {{ font-size: 1.4em; }} h2 {{ font-size: 1.1em; margin-top: 1.4em; }}
table {{ border-collapse: collapse; font-size: 0.85em; }}
td, th {{ border: 1px solid #999; padding: 0.2em 0.45em; text-align: left; }}
th {{ background: #eee; }}
img {{ max-width: 100%; }}
.verdict {{ padding: 0.5em; border: 2px solid {"#2a7" if ok else "#b00020"};
  color: {"#111" if ok else "#b00020"}; font-weight: {"normal" if ok else "bold"}; }}
@media print {{ body {{ margin: 0; }} a {{ color: #111; text-decoration: none; }}
  table, img {{ page-break-inside: avoid; }} .view3d {{ display: none; }} }}
</style>
</head>
<body>
<h1>{esc(title)}</h1>
<p class="verdict">{esc(bom.assembly)}</p>
<img src="{esc(views)}" alt="the robot from four sides and from above, every part numbered">
{view}
<h2>Mounting order</h2>
<p>Print <code>chassis.stl</code> (or <code>chassis.3mf</code>) as it is (+z up, no support);
press the heat-set inserts into the two holes of every organ face; then mount the parts
in this order, each lowered from above. Positions are the centre of the chassis face each
organ sits on, in mm from the head centre (robot axes, +z up); orientations are extrinsic
rotations about x, then y, then z (as in <code>blueprint.csv</code>, there in metres and
radians).</p>
<table>
<tr>{"".join(f"<th>{esc(h)}</th>" for h in HEADER)}</tr>
{table}
</table>
<h2>Fasteners per organ mount</h2>
<ul>{fastener_notes}</ul>
<h2>Bill of materials</h2>
<table>
<tr><th>part</th><th>kind</th><th>count</th><th>mass (g)</th><th>note</th></tr>
{bom_rows}
<tr><th>total</th><th></th><th></th><th>{bom.total_mass * 1000:.1f}</th><th></th></tr>
</table>
<p>Printer {esc(bom.printer)}, {esc(bom.material)}: about {bom.chassis.time / 3600:.1f} h,
{bom.chassis.filament_length:.1f} m of filament ({esc(bom.chassis.source)}).</p>
<h2>Files</h2>
<ul>
{files}
</ul>
</body>
</html>
"""
    return write_text_atomic(path, text)


def write_assembly(model: RobotModel, design: Design, plan: MountingPlan,
                   bom: BillOfMaterials, directory: str | Path, *,
                   links: dict[str, str], catalogue: Catalogue | None = None,
                   title: str = "Assembly sheet", scene: Triangles | None = None,
                   glb: bytes | None = None) -> list[str]:
    """Write the sheet into a bundle directory: views picture, PDF, HTML.

    Args:
        model: the robot.
        design: its design.
        plan: its mounting plan.
        bom: its bill of materials.
        directory: the bundle directory.
        links: files of the bundle to list on the page (relative path -> what it is); the
            sheet adds its PDF.
        catalogue: the catalogue of the design (default: shipped).
        title: the page title.
        scene: ``Triangles.of(model)`` when the caller has it already (the bundle shares it
            with ``preview.png``); default: computed here.
        glb: the robot's ``robot.glb`` bytes, for the page's 3D view (none when None).

    Returns:
        the relative paths written.
    """
    out = Path(directory)
    (out / VIEWS_PNG).parent.mkdir(parents=True, exist_ok=True)
    views = draw_views(model, plan, scene=scene)
    write_png(out / VIEWS_PNG, views)
    rows = sheet_rows(model, design, plan, catalogue=catalogue)
    write_assembly_pdf(out / "assembly.pdf", sheet_page(views, rows, title, bom))
    links = {**links, "assembly.pdf": "this sheet as a PDF"}
    write_assembly_html(out / "assembly.html", rows, bom, title=title, views=VIEWS_PNG,
                        links=links, glb=glb)
    return [VIEWS_PNG, "assembly.pdf", "assembly.html"]


__all__ = ["VIEWS", "VIEWS_PNG", "SheetRow", "draw_views", "sheet_page", "sheet_rows",
           "write_assembly", "write_assembly_html", "write_assembly_pdf"]
