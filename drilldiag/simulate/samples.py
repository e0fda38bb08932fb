"""The bundled sample cases (sample_data/): the paper's flow-loop cases (Sec. 8) re-enacted on the
simulator, plus a pack-off, a pump stop and restart, and an hour without incidents.

Every case starts with 600 s incident-free at the operating point for calibration. Values are chosen from
the paper's text and Fig. 9 where it gives them (loss sizes, washout and gas positions, incident counts),
otherwise from physics; none is tuned to make the diagnosis look good.
"""

from __future__ import annotations

from dataclasses import dataclass

from drilldiag.simulate.scenario import Incident, Scenario, steps


@dataclass(frozen=True)
class SampleCase:
    name: str
    file: str
    title: str
    story: str
    scenario: Scenario


def _case(
    name,
    title,
    story,
    duration_s,
    incidents=(),
    pump=((0.0, 1300.0),),
    setpoint=((0.0, 15.0),),
    seed=0,
    suffix=".csv",
) -> SampleCase:
    scenario = Scenario(
        duration_s=duration_s,
        pump_lpm=tuple(pump),
        choke_setpoint_bar=tuple(setpoint),
        incidents=tuple(incidents),
        seed=seed,
        calibration_s=600.0,
        name=name,
    )
    return SampleCase(name, name + suffix, title, story, scenario)


def sample_cases() -> tuple[SampleCase, ...]:
    return (
        _case(
            "washout",
            "Drillstring washout at position 3",
            "A hole opens in the drillstring 700 m from the bit and grows over three minutes to leak "
            "250 L/min into the annulus: pump pressure falls, the returns do not change.",
            1800.0,
            [Incident("washout", 900.0, 1560.0, 250.0, position=3, ramp_s=180.0)],
            seed=101,
        ),
        _case(
            "lost_circulation",
            "Lost circulation of about 1000, 500 and 300 L/min at position 1",
            "Just above the bit the formation takes 1000, then 500, then 300 L/min; the choke closes to hold "
            "its pressure and the return flow drops by the loss.",
            2100.0,
            [
                Incident("lost_circulation", 700.0, 880.0, 1000.0, position=1, ramp_s=10.0),
                Incident("lost_circulation", 1100.0, 1280.0, 500.0, position=1, ramp_s=10.0),
                Incident("lost_circulation", 1740.0, 1920.0, 300.0, position=1, ramp_s=10.0),
            ],
            pump=((0.0, 1500.0),),
            seed=102,
        ),
        _case(
            "gas_influx_a",
            "Gas influx A: one influx",
            "Nitrogen enters mid-annulus at 120 L/min for three minutes, expands on its way to the choke and "
            "leaves through it over the next quarter of an hour.",
            1800.0,
            [Incident("gas_influx", 800.0, 980.0, 120.0, ramp_s=5.0)],
            seed=103,
        ),
        _case(
            "gas_influx_b",
            "Gas influx B: one small, one short large, one long large influx",
            "Three influxes mid-annulus: 40 L/min for two minutes, 150 L/min for one minute, then 150 L/min "
            "for seven minutes; gas from each is still in the annulus when the next arrives.",
            2400.0,
            [
                Incident("gas_influx", 700.0, 820.0, 40.0, ramp_s=5.0),
                Incident("gas_influx", 1100.0, 1160.0, 150.0, ramp_s=5.0),
                Incident("gas_influx", 1500.0, 1920.0, 150.0, ramp_s=5.0),
            ],
            seed=104,
        ),
        _case(
            "bit_plugging",
            "Bit plugging: two large and two small pluggings",
            "Cuttings block 40 %, then 10 %, then 35 %, then 8 % of the nozzle area for two minutes each: "
            "pump and bit pressures jump, the annulus does not notice.",
            1900.0,
            [
                Incident("bit_plugging", 700.0, 820.0, 0.40, ramp_s=5.0),
                Incident("bit_plugging", 1000.0, 1120.0, 0.10, ramp_s=5.0),
                Incident("bit_plugging", 1300.0, 1420.0, 0.35, ramp_s=5.0),
                Incident("bit_plugging", 1600.0, 1720.0, 0.08, ramp_s=5.0),
            ],
            seed=105,
        ),
        _case(
            "pack_off",
            "Pack-off at position 2",
            "Cuttings pack around the pipe 450 m from the bit and build up over two minutes to a 3 bar "
            "restriction: every pressure below it rises, those above it hold.",
            1500.0,
            [Incident("pack_off", 800.0, 1300.0, 3.0, position=2, ramp_s=120.0)],
            seed=106,
        ),
        _case(
            "pump_stop_restart",
            "Pump stop and restart, no incident",
            "The pumps ramp down for a connection, stay off five minutes with the choke shut to trap the "
            "back-pressure, then restart: no incident, but every signal moves.",
            1800.0,
            pump=((0.0, 1300.0), (800.0, 1300.0), (830.0, 0.0), (1130.0, 0.0), (1190.0, 1300.0)),
            seed=107,
        ),
        _case(
            "incident_free_1h",
            "One hour incident-free with pump-rate steps and choke set-point moves",
            "An hour of normal operation: the pump steps between 600 and 1500 L/min and the choke set-point "
            "moves between 10 and 20 bar; nothing goes wrong, so every alarm here is a false alarm.",
            3600.0,
            pump=steps(
                [1300, 1000, 1500, 800, 1300, 600, 1200, 1300], hold_s=420.0, ramp_s=40.0, start_s=0.0
            ),
            setpoint=(
                (0.0, 15.0),
                (900.0, 15.0),
                (930.0, 20.0),
                (1800.0, 20.0),
                (1830.0, 12.0),
                (2700.0, 12.0),
                (2720.0, 10.0),
                (3100.0, 10.0),
                (3140.0, 16.0),
            ),
            seed=108,
            suffix=".parquet",
        ),
    )
