"""The bill of materials' sourcing: supplier, part number and unit cost from the
catalogue, the chassis' filament at the material's price, a total over the known costs;
and the catalogue's and profile's checks of those fields."""

import csv
import io
import json
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from are_design import build, decode, load_profiles, random_genome
from are_design.catalogue import MAX_SOURCING_TEXT, Catalogue, Sourcing
from are_design.errors import FormatError
from are_design.print_profiles import _material
from are_evo.cli import main
from exports.bom import COLUMNS, bill_of_materials
from exports.mounting import mounting_plan

SHIPPED = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())


def catalogue_with(**sourcing: dict | None) -> Catalogue:
    """The shipped catalogue with the given ``sourcing`` per component (``head`` too)."""
    doc = json.loads(json.dumps(SHIPPED))
    for name, value in sourcing.items():
        (doc["head"] if name == "head" else doc["components"][name])["sourcing"] = value
    return Catalogue.from_json(json.dumps(doc))


@pytest.fixture(scope="module")
def robot():
    design = decode(random_genome(np.random.default_rng(3)))  # 4 limbs and 3 wheels
    return design, build(design)


def rows_of(bom) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(bom.to_csv())))


def test_the_shipped_catalogue_knows_no_price_and_the_columns_stay_empty(robot):
    design, model = robot
    catalogue = Catalogue.default()
    assert catalogue.head_sourcing == Sourcing()
    assert all(c.sourcing == Sourcing() for c in catalogue.components.values())
    bom = bill_of_materials(model, plan=mounting_plan(design))
    rows = rows_of(bom)
    assert tuple(rows[0]) == COLUMNS
    for row in rows[:-1]:
        assert row["supplier"] == row["part_number"] == row["unit_cost"] == row["cost"] == ""
    total = bom.total_cost
    assert (total.total, total.priced, total.lines) == (None, 0, len(bom.lines))
    assert "no unit cost known for any of the 6 lines" in rows[-2]["note"]
    assert "**Cost**: no unit cost known" in bom.to_markdown()


def test_known_unit_costs_are_listed_and_added(robot):
    design, model = robot
    catalogue = catalogue_with(
        wheel={"supplier": "=HYPERLINK(\"http://x\")", "part_number": "WM-60 | A",
               "unit_cost": 12.5, "currency": "EUR"},
        head={"supplier": "Shop", "part_number": None, "unit_cost": 0, "currency": "EUR"})
    material = replace(load_profiles().material(), price_per_kg=20.0, currency="EUR")
    bom = bill_of_materials(model, plan=mounting_plan(design), catalogue=catalogue,
                            material=material)
    rows = {row["part"]: row for row in rows_of(bom)}
    wheel = rows["wheel organ"]
    assert wheel["supplier"] == "'=HYPERLINK(\"http://x\")"  # no formula in a spreadsheet
    assert (wheel["part_number"], wheel["unit_cost"], wheel["currency"]) == (
        "WM-60 | A", "12.50", "EUR")
    assert float(wheel["cost"]) == pytest.approx(12.5 * int(wheel["count"]))
    chassis = rows["chassis"]
    assert float(chassis["unit_cost"]) == pytest.approx(bom.chassis.filament_mass * 20.0,
                                                        abs=0.005)
    assert "filament at 20 EUR/kg" in chassis["note"]
    assert rows["head"]["cost"] == "0.00" and rows["limb organ"]["cost"] == ""
    expected = 12.5 * 3 + bom.chassis.filament_mass * 20.0
    assert bom.total_cost.total == pytest.approx(expected)
    assert float(rows["total"]["cost"]) == pytest.approx(expected, abs=0.005)
    assert rows["total"]["currency"] == "EUR"
    # limbs (4) and the fasteners (14 + 14) have no unit cost
    assert rows["total"]["note"].endswith("over the 3 of 6 lines with a unit cost; 3 lines "
                                          "(32 parts) have none")
    assert "WM-60 \\| A" in bom.to_markdown()
    assert f"cost: {expected:.2f} EUR" in bom.to_text()


def test_costs_in_two_currencies_are_not_added(robot):
    design, model = robot
    bom = bill_of_materials(model, plan=mounting_plan(design), catalogue=catalogue_with(
        wheel={"unit_cost": 10, "currency": "USD"}, castor=None,
        limb={"unit_cost": 30, "currency": "EUR"}))
    total = bom.total_cost
    assert total.total is None and total.currencies == ("EUR", "USD")
    assert rows_of(bom)[-2]["cost"] == ""
    assert total.describe().startswith("costs in EUR, USD, not added")


def test_are_bom_lists_a_catalogues_sourcing(robot, tmp_path, capsys):
    genome = tmp_path / "g.json"
    genome.write_text(random_genome(np.random.default_rng(3)).to_json())
    doc = json.loads(json.dumps(SHIPPED))
    doc["components"]["limb"]["sourcing"] = {"supplier": "Servo Shop", "part_number": "S-1",
                                             "unit_cost": 40, "currency": "GBP"}
    (tmp_path / "cat.json").write_text(json.dumps(doc))
    assert main(["bom", str(genome), "--catalogue", str(tmp_path / "cat.json"), "--csv"]) == 0
    rows = {r["part"]: r for r in csv.DictReader(io.StringIO(capsys.readouterr().out))}
    assert (rows["limb organ"]["supplier"], rows["limb organ"]["cost"]) == ("Servo Shop",
                                                                            "160.00")
    assert rows["total"]["cost"] == "160.00" and rows["total"]["currency"] == "GBP"


@pytest.mark.parametrize(("sourcing", "problem"), [
    ({"unit_cost": -1, "currency": "EUR"}, "wheel.sourcing.unit_cost: -1 is not a finite"),
    ({"unit_cost": "12", "currency": "EUR"}, "wheel.sourcing.unit_cost: '12' is not a"),
    ({"unit_cost": True, "currency": "EUR"}, "wheel.sourcing.unit_cost: True is not a"),
    ({"unit_cost": 3}, "wheel.sourcing.currency: ''; a unit_cost needs three capital"),
    ({"unit_cost": 3, "currency": "eur"}, "wheel.sourcing.currency: 'eur'"),
    ({"supplier": "a\nb"}, "wheel.sourcing.supplier: holds the control character U+000A"),
    ({"part_number": "x\u202ey"}, "wheel.sourcing.part_number: holds the control character "
                                  "U+202E"),
    ({"supplier": "s" * (MAX_SOURCING_TEXT + 1)}, "wheel.sourcing.supplier: 201 characters"),
    ({"supplier": 7}, "wheel.sourcing.supplier: 7 is not a text"),
    ({"price": 3}, "wheel.sourcing.price: unknown field; use supplier, part_number"),
    ("Pololu", "components.wheel.sourcing: must be an object"),
])
def test_bad_sourcing_is_one_line_naming_the_field(sourcing, problem):
    with pytest.raises(FormatError) as refused:
        catalogue_with(wheel=sourcing)
    assert problem in str(refused.value) and "\n" not in str(refused.value)


def test_a_head_sourcing_is_checked_too():
    with pytest.raises(FormatError, match=r"^head\.sourcing\.unit_cost: -0\.5 is not a finite"):
        catalogue_with(head={"unit_cost": -0.5, "currency": "EUR"})
    with pytest.raises(FormatError, match="Infinity is not a JSON number"):  # the reader's
        catalogue_with(head={"unit_cost": float("inf"), "currency": "EUR"})


@pytest.mark.parametrize(("fields", "problem"), [
    ({"price_per_kg": -2.0, "currency": "EUR"}, "materials.PLA.price_per_kg: -2.0 is not"),
    ({"price_per_kg": 20.0}, "materials.PLA.currency: ''; a price_per_kg needs a currency"),
    ({"nozzle_temperature": "hot"}, "materials.PLA.nozzle_temperature: 'hot' is not"),
])
def test_bad_material_prices_and_temperatures_are_refused(fields, problem):
    base = {"density": 1240.0, "filament_diameter": 0.00175}
    assert _material("PLA", base).price_per_kg is None
    with pytest.raises(FormatError, match="^" + problem.replace("(", r"\(")):
        _material("PLA", base | fields)
    assert _material("PLA", base | {"price_per_kg": 21, "currency": "EUR"}).price_per_kg == 21
