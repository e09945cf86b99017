"""The assembly sheet in an exported bundle: files, references, table, verdict."""

import csv
import io
import re
import zlib
from html.parser import HTMLParser

import numpy as np
import pytest
from fpdf import image_parsing
from mounting_cases import hook_catalogue, hook_design
from PIL import Image

from are_design import decode, random_genome
from exports.assembly import draw_views
from exports.blueprint import parse_blueprint
from exports.bundle import export_bundle
from exports.mounting import HEAD
from exports.raster import Triangles


class References(HTMLParser):
    """Every src and href of a page, and the text of its table cells."""

    def __init__(self):
        super().__init__()
        self.refs, self.cells, self._cell = [], [], None

    def handle_starttag(self, tag, attrs):
        self.refs += [value for name, value in attrs if name in ("src", "href")]
        if tag == "td":
            self._cell = ""

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag == "td":
            self.cells.append(self._cell)
            self._cell = None


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    genome = random_genome(np.random.default_rng(11))
    return export_bundle(decode(genome), tmp_path_factory.mktemp("b") / "robot", genome=genome)


def page(bundle):
    parser = References()
    parser.feed((bundle.directory / "assembly.html").read_text())
    return parser


def test_the_page_references_only_files_that_exist(bundle):
    refs = page(bundle).refs
    assert "assembly/views.png" in refs and "assembly.pdf" in refs and "bom.csv" in refs
    for ref in refs:
        assert "://" not in ref and not ref.startswith("/"), ref
        assert (bundle.directory / ref).is_file(), ref
        assert ref in bundle.files
    text = (bundle.directory / "assembly.html").read_text()
    # its scripts are inline (the 3D view and its robot's data): nothing to fetch
    assert re.findall(r"<script[^>]*>", text) == [
        '<script type="application/octet-stream" id="robot-view-0">', "<script>"]
    assert "http://" not in text and "https://" not in text


def test_the_sheet_files(bundle):
    d = bundle.directory
    assert (d / "assembly.pdf").read_bytes()[:5] == b"%PDF-"
    with Image.open(d / "assembly" / "views.png") as image:
        assert image.format == "PNG" and image.width >= 800 and image.height >= 300
    for name in ("assembly.html", "assembly.pdf", "assembly/views.png", "bom.csv",
                 "blueprint.csv"):
        assert name in bundle.files


def test_the_views_are_the_same_with_a_shared_scene(bundle):
    views = draw_views(bundle.model, bundle.plan)
    assert np.array_equal(views, draw_views(bundle.model, bundle.plan,
                                            scene=Triangles.of(bundle.model)))
    with Image.open(bundle.directory / "assembly" / "views.png") as image:
        assert np.array_equal(np.asarray(image.convert("RGB")), views)  # as the bundle drew it


def test_the_table_lists_the_parts_in_mounting_order(bundle):
    cells = page(bundle).cells
    plan, model = bundle.plan, bundle.model
    names = ["head" if p == HEAD else model.organs[p].links[0].rsplit("_", 1)[0]
             for p in plan.order]
    steps = [cells.index(name) for name in names]
    assert steps == sorted(steps)  # the rows come in mounting order
    assert cells[steps[0] - 1] == "1"
    rows = parse_blueprint((bundle.directory / "blueprint.csv").read_text())
    for row, part in zip(rows[1:], [p for p in plan.order if p != HEAD], strict=True):
        name = model.organs[part].links[0].rsplit("_", 1)[0]
        position = cells[cells.index(name) + 2]
        assert position == " ".join(f"{v * 1000:.1f}" for v in row[2:5])


def test_report_carries_the_bill_of_materials(bundle):
    report = (bundle.directory / "report.md").read_text()
    assert "# Printability" in report and "# Bill of materials" in report
    assert "| total |  | " in report
    assert "**Assembly**: assemblable" in report


def test_a_robot_that_cannot_be_assembled_is_flagged_everywhere(tmp_path):
    bundle = export_bundle(hook_design(), tmp_path / "robot", catalogue=hook_catalogue())
    d = bundle.directory
    assert not bundle.plan.assemblable
    rows = list(csv.DictReader(io.StringIO((d / "bom.csv").read_text())))
    assert rows[-1]["part"] == "assembly" and rows[-1]["note"].startswith("NOT assemblable")
    assert "**Assembly**: NOT assemblable" in (d / "report.md").read_text()
    html = (d / "assembly.html").read_text()
    assert "NOT assemblable: no order exists for organ 0, organ 1" in html
    assert (d / "assembly.pdf").is_file()


def test_formats_can_leave_the_sheet_out(tmp_path):
    design = decode(random_genome(np.random.default_rng(3)))
    bundle = export_bundle(design, tmp_path / "robot", formats=["stl", "bom"])
    assert "bom.csv" in bundle.files and "assembly.html" not in bundle.files
    assert not (tmp_path / "robot" / "blueprint.csv").exists()


def test_the_pdf_shows_the_views_pixels(bundle):
    """The page's image is views.png, pixel for pixel (deflated at the sheet's own level,
    which leaves fpdf2's process-wide setting as it was)."""
    pdf = (bundle.directory / "assembly.pdf").read_bytes()
    found = re.search(rb"<<([^<>]*<<[^<>]*>>[^<>]*/Subtype /Image[^<>]*)>>\nstream\n", pdf)
    head = found.group(1)
    length, width, height = (int(re.search(rb"/%s (\d+)" % key, head).group(1))
                             for key in (b"Length", b"Width", b"Height"))
    data = zlib.decompress(pdf[found.end():found.end() + length])
    rows = np.frombuffer(data, np.uint8).reshape(height, 1 + 3 * width)
    assert not rows[:, 0].any()  # every row unfiltered (PNG predictor type 0)
    with Image.open(bundle.directory / "assembly" / "views.png") as image:
        views = np.asarray(image.convert("RGB"))
    assert np.array_equal(rows[:, 1:].reshape(height, width, 3), views)
    assert image_parsing.SETTINGS.compression_level == -1  # fpdf2's default, untouched
