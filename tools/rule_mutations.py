"""Break each documented rule in the code, one at a time, and check that its guarding test fails.

    .venv/bin/python tools/rule_mutations.py            # every mutation (about 8 CPU-minutes)
    .venv/bin/python tools/rule_mutations.py P1 L4      # only these
    .venv/bin/python tools/rule_mutations.py --list     # the table, without running anything

Each mutation replaces one exact snippet of a source file (it must occur exactly once, so a moved or
renamed constant makes the tool say so instead of testing nothing), runs the guarding tests with
``pytest -x -n 0``, and writes the file back however the run ends. A mutation is *caught* when the tests
fail. docs/testing.md holds the resulting table; when code moves, update the file and snippet here, not
the tests.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTEST_OPTIONS = ("-x", "-q", "-n", "0", "-p", "no:cacheprovider")
LOGS = "tests/logs/test_log_format_rules.py"
LAS_TIME = "tests/logs/test_log_las_time.py"
WITSML_TESTS = "tests/logs/test_log_witsml.py"
RULES = "tests/pipeline/test_documented_rules.py"
DIAG = "tests/pipeline/test_diagnosis_rules.py"
APP = "tests/app/test_readouts_derived.py"
VALIDATION = "drilldiag/logs/validation.py"
WITSML = "drilldiag/logs/witsml.py"
DIAGNOSER = "drilldiag/pipeline/diagnoser.py"
DECISION = "drilldiag/pipeline/decision.py"
CALIBRATION = "drilldiag/pipeline/calibration.py"
EVENTS = "drilldiag/detection/events.py"
RIG = "drilldiag/pipeline/rigstate.py"
REFERENCE = "drilldiag/pipeline/reference.py"
READOUTS = "app/views/tuning/readouts.py"


@dataclass(frozen=True)
class Mutation:
    key: str
    rule: str  # the rule as documented, with its place in the docs
    path: str
    edits: tuple[tuple[str, str], ...]  # (exact snippet, replacement)
    tests: tuple[str, ...]  # pytest node ids that must fail


def m(key, rule, path, old, new, *tests):
    return Mutation(key, rule, path, ((old, new),), tests)


MUTATIONS = (
    # ------------------------------------------------------------------ docs/log_formats.md
    m("L1", "CSV: UTF-8, a BOM is fine (Formats)", "drilldiag/logs/tables.py",
      'data.decode("utf-8-sig")', 'data.decode("utf-8")',
      f"{LOGS}::test_a_utf8_byte_order_mark_is_fine"),
    m("L2", "wrong delimiter `|` named (Validation rules)", "drilldiag/logs/tables.py",
      ', "|": "vertical bar"}', "}",
      f"{LOGS}::test_a_wrong_delimiter_is_named"),
    m("L3", "at most five occurrences listed, then 'and N more' (Validation rules)", VALIDATION,
      "_SHOWN = 5", "_SHOWN = 1",
      f"{LOGS}::test_at_most_five_occurrences_are_listed_then_and_n_more"),
    m("L4", "choke opening outside 0-100 % by more than 0.5 points: error", VALIDATION,
      "CHOKE_TOLERANCE_PCT = 0.5", "CHOKE_TOLERANCE_PCT = 0.99",
      f"{LOGS}::test_choke_opening_beyond_half_a_point_is_an_error"),
    m("L4b", "choke opening within 0.5 points: kept as measured", VALIDATION,
      "CHOKE_TOLERANCE_PCT = 0.5", "CHOKE_TOLERANCE_PCT = 0.3",
      f"{LOGS}::test_choke_opening_within_half_a_point_of_0_100_is_kept_as_measured"),
    m("L5", "grid over 20x rows and a million samples: refused as too irregular", VALIDATION,
      "if not grid_steps < max(20 * len(t), 1_000_000):", "if False:",
      f"{LOGS}::test_a_log_whose_grid_would_exceed_a_million_samples_is_refused_as_too_irregular"),
    m("L5b", "... and not below a million samples", VALIDATION,
      "max(20 * len(t), 1_000_000)", "max(20 * len(t), 500_000)",
      f"{LOGS}::test_a_grid_under_a_million_samples_is_resampled"),
    m("L6", "pressure below -1 bar gauge: error", VALIDATION,
      "MIN_PRESSURE_BAR = -1.0", "MIN_PRESSURE_BAR = -2.0",
      f"{LOGS}::test_pressure_just_above_full_vacuum_is_kept_and_below_is_an_error"),
    m("L7", "pump flow below -max(10 L/min, 2 % of the largest reading): error", VALIDATION,
      "FLOW_TOLERANCE_FRACTION = 0.02", "FLOW_TOLERANCE_FRACTION = 0.04",
      f"{LOGS}::test_pump_flow_limit_is_two_percent_of_the_largest_reading_at_least_ten"),
    m("L8", "... at least 10 L/min", VALIDATION,
      "FLOW_TOLERANCE_LPM = 10.0", "FLOW_TOLERANCE_LPM = 5.0",
      f"{LOGS}::test_pump_flow_limit_is_ten_lpm_on_a_small_pump"),
    m("L9", "Coriolis q_c below -max(10 L/min, 10 % of span): error", VALIDATION,
      "CORIOLIS_TOLERANCE_FRACTION = 0.10", "CORIOLIS_TOLERANCE_FRACTION = 0.20",
      f"{LOGS}::test_coriolis_limit_is_ten_percent_of_span_with_a_notice_beyond_the_pump_rule"),
    m("L10", "p_p or p_c above 1035 bar: wrong unit", VALIDATION,
      "MAX_SURFACE_PRESSURE_BAR = 1035.0", "MAX_SURFACE_PRESSURE_BAR = 1100.0",
      f"{LOGS}::test_unit_plausibility_limits"),
    m("L11", "p_d or p_a above 2070 bar: wrong unit", VALIDATION,
      "MAX_DOWNHOLE_PRESSURE_BAR = 2070.0", "MAX_DOWNHOLE_PRESSURE_BAR = 2200.0",
      f"{LOGS}::test_unit_plausibility_limits"),
    m("L12", "a flow above 20 000 L/min: wrong unit", VALIDATION,
      "MAX_FLOW_LPM = 20_000.0", "MAX_FLOW_LPM = 25_000.0",
      f"{LOGS}::test_unit_plausibility_limits"),
    m("L13", "a pump flow never above 2 L/min: wrong unit", VALIDATION,
      "MIN_PUMPING_FLOW_LPM = 2.0", "MIN_PUMPING_FLOW_LPM = 1.5",
      f"{LOGS}::test_a_pump_flow_never_above_two_lpm_looks_like_cubic_metres"),
    m("L14", "a choke opening within 0-1: a fraction", VALIDATION,
      "0 < peak(choke) <= 1.0", "0 < peak(choke) <= 0.5",
      f"{LOGS}::test_a_choke_opening_within_0_1_looks_like_a_fraction"),
    m("L15", "period snapped to a round logger period within 2 %", VALIDATION,
      "SNAP_FRACTION = 0.02", "SNAP_FRACTION = 0.01",
      f"{LOGS}::test_a_step_one_and_a_half_percent_off_is_snapped_then_resampled"),
    m("L15b", "... not beyond 2 %", VALIDATION,
      "SNAP_FRACTION = 0.02", "SNAP_FRACTION = 0.04",
      f"{LOGS}::test_a_step_three_percent_off_a_round_period_is_not_snapped"),
    m("L16", "round periods 1, 2, 2.5, 5 x 10^k s", VALIDATION,
      "(1.0, 2.0, 2.5, 5.0, 10.0)", "(1.0, 2.0, 5.0, 10.0)",
      f"{LOGS}::test_the_round_periods_are_1_2_2_5_and_5_per_decade"),
    m("L17", "steps within 1 % of the period: times kept, else resampled", VALIDATION,
      "JITTER_FRACTION = 0.01", "JITTER_FRACTION = 0.02",
      f"{LOGS}::test_steps_within_one_percent_are_kept_beyond_are_resampled"),
    m("L18", "grid points inside a step over 1.5 periods become NaN", VALIDATION,
      "> 1.5 * period", "> 2.0 * period",
      f"{LOGS}::test_grid_points_inside_a_step_longer_than_one_and_a_half_periods_are_missing"),
    m("L19", "NaN gaps of at most 2.0 s bridged, longer split", VALIDATION,
      "MAX_BRIDGE_S = 2.0", "MAX_BRIDGE_S = 3.0",
      f"{LOGS}::test_gaps_of_up_to_two_seconds_are_bridged_longer_ones_split"),
    m("L19b", "... or three sample periods where that is longer (slow logs)", VALIDATION,
      "MAX_BRIDGE_PERIODS = 3", "MAX_BRIDGE_PERIODS = 2",
      f"{LAS_TIME}::test_slow_logs_bridge_up_to_three_periods",
      f"{LOGS}::test_gaps_of_up_to_two_seconds_are_bridged_longer_ones_split"),
    m("L20", "a row is missing when any measured channel is NaN", VALIDATION,
      "missing = ~np.isfinite(values).all(axis=1)", "missing = ~np.isfinite(values).any(axis=1)",
      f"{LOGS}::test_a_row_is_missing_when_any_measured_channel_is_nan"),
    m("L21", "empty cells, NA, nan are missing values (Formats)", "drilldiag/logs/tables.py",
      "low_memory=False,", "low_memory=False, keep_default_na=False,",
      f"{LOGS}::test_empty_na_and_nan_cells_are_missing_values"),
    m("L22", "a log sampled more slowly than every 20 s: refused (MAX_SAMPLE_PERIOD_S)", VALIDATION,
      "MAX_SAMPLE_PERIOD_S = 20.0", "MAX_SAMPLE_PERIOD_S = 200.0",
      f"{LAS_TIME}::test_time_in_milliseconds_read_as_seconds_is_refused"),
    m("L22b", "... and a 20 s log accepted", VALIDATION,
      "MAX_SAMPLE_PERIOD_S = 20.0", "MAX_SAMPLE_PERIOD_S = 10.0",
      f"{LAS_TIME}::test_time_in_milliseconds_read_as_seconds_is_refused"),
    m("L23", "WITSML: each curve's own <nullValue> is a missing value (Formats)", WITSML,
      "nulls = {header.null_value, header.curve_nulls.get(mnemonic)} - {None}",
      "nulls = {header.null_value} - {None}",
      f"{WITSML_TESTS}::test_null_values_of_the_log_and_of_a_curve_are_missing"),
    m("L23b", "WITSML: the log's <nullValue> is a missing value (Formats)", WITSML,
      "header.null_value = text or None", "header.null_value = None",
      f"{WITSML_TESTS}::test_null_values_of_the_log_and_of_a_curve_are_missing"),
    m("L24", "LAS 3.0 with a delimiter other than SPACE: refused (Formats)", "drilldiag/logs/las.py",
      'if delimiter != "SPACE":', "if False:",
      f"{LAS_TIME}::test_las3_with_commas_is_refused"),
    m("L25", "WITSML: a document type declaration is refused (Formats, hostile XML)", WITSML,
      "forbid_dtd=True", "forbid_dtd=False",
      f"{WITSML_TESTS}::test_a_document_type_declaration_is_refused_even_without_entities"),
    m("L25b", "WITSML: entities are refused (billion laughs; Formats, hostile XML)", WITSML,
      "forbid_dtd=True", "forbid_dtd=False, forbid_entities=False",
      f"{WITSML_TESTS}::test_hostile_xml_is_refused_before_expansion"),
    # ------------------------------------------------------------------ docs/method.md
    m("P1", "types re-decided every 0.5 s of an alarm", DECISION,
      "ISOLATION_PERIOD_S = 0.5", "ISOLATION_PERIOD_S = 5.0",
      f"{DIAG}::test_types_are_re_decided_every_half_second_of_an_alarm"),
    m("P2", "a position is reported only when it beats the next by 3 nats", DECISION,
      "LOCALIZATION_MARGIN_NATS = 3.0", "LOCALIZATION_MARGIN_NATS = 0.0",
      f"{DIAG}::test_a_position_within_3_nats_of_the_next_is_not_reported"),
    m("P2b", "... and is reported beyond 3 nats", DECISION,
      "LOCALIZATION_MARGIN_NATS = 3.0", "LOCALIZATION_MARGIN_NATS = 5.0",
      f"{DIAG}::test_a_position_more_than_3_nats_ahead_is_reported"),
    m("P3", "an event's position is its last decision's", EVENTS,
      "final = first + int(np.flatnonzero(same)[-1])", "final = first + int(np.flatnonzero(same)[0])",
      f"{RULES}::test_the_events_position_is_its_last_decision"),
    m("P4", "washout magnitude q_p (1 - sqrt(θ̂_b/θ_b0))", DECISION,
      "return float(q_p * (1.0 - np.sqrt(", "return 2 * float(q_p * (1.0 - np.sqrt(",
      f"{DIAG}::test_a_washout_is_sized_as_the_leak"),
    m("P5", "bit plugging magnitude 1 - (θ_b0/θ̂_b)^½", DECISION,
      "return float(1.0 - 1.0 / np.sqrt(", "return 2 * float(1.0 - 1.0 / np.sqrt(",
      f"{DIAG}::test_a_plugging_is_sized_as_the_plugged_nozzle_area"),
    m("P6", "pack-off magnitude Δθ̂_a·f_a(q_p) in bar", DECISION,
      "return float(relative_a * theta_a", "return 2 * float(relative_a * theta_a",
      f"{DIAG}::test_a_pack_off_is_sized_as_the_extra_annulus_loss_in_bar"),
    m("P7", "stretches less than 30 s apart merge", EVENTS,
      "merge_gap_s: float = 30.0", "merge_gap_s: float = 10.0",
      f"{RULES}::test_stretches_less_than_30_s_apart_merge"),
    m("P7b", "... and not more than 30 s apart", EVENTS,
      "merge_gap_s: float = 30.0", "merge_gap_s: float = 60.0",
      f"{RULES}::test_stretches_less_than_30_s_apart_merge"),
    m("P8", "one unbroken second confirms an event", EVENTS,
      "confirm_s: float = 1.0", "confirm_s: float = 0.5",
      f"{RULES}::test_one_unbroken_second_above_threshold_confirms_an_event"),
    m("P8b", "... not less", EVENTS,
      "confirm_s: float = 1.0", "confirm_s: float = 2.0",
      f"{RULES}::test_one_unbroken_second_above_threshold_confirms_an_event"),
    m("P9", "reporting floor 10 L/min for flow-like incidents", EVENTS,
      "flow_lpm: float = 10.0", "flow_lpm: float = 5.0",
      f"{RULES}::test_flow_like_incidents_need_10_lpm_or_1_percent_of_the_pump_flow"),
    m("P10", "reporting floor 1 % of the pump flow", EVENTS,
      "flow_fraction: float = 0.01", "flow_fraction: float = 0.02",
      f"{RULES}::test_flow_like_incidents_need_10_lpm_or_1_percent_of_the_pump_flow"),
    m("P11", "reporting floor 0.1 bar (pack-off, plugging's bit loss)", EVENTS,
      "pressure_bar: float = 0.1", "pressure_bar: float = 0.05",
      f"{RULES}::test_a_pack_off_needs_0_1_bar"),
    m("P12", "reporting floor 1 % of the nozzle area (plugging)", EVENTS,
      "plugged_fraction: float = 0.01", "plugged_fraction: float = 0.005",
      f"{RULES}::test_a_plugging_needs_0_1_bar_of_extra_bit_loss_and_1_percent_of_the_nozzle_area"),
    m("P13", "a pump-rate change costs 30 s settling", RIG,
      "settle_s: float = 30.0", "settle_s: float = 20.0",
      f"{RULES}::test_a_pump_rate_change_costs_the_ramp_then_30_s_settling_then_30_s_re_referencing"),
    m("P14", "... then 30 s re-referencing", RIG,
      "reference_s: float = 30.0", "reference_s: float = 40.0",
      f"{RULES}::test_a_pump_rate_change_costs_the_ramp_then_30_s_settling_then_30_s_re_referencing"),
    m("P15", "a move of more than 1 % over 30 s starts the sequence", RIG,
      "ramp_threshold_fraction: float = 0.01", "ramp_threshold_fraction: float = 0.02",
      f"{RULES}::test_a_move_of_more_than_1_percent_at_least_10_lpm_over_30_s_starts_the_sequence"),
    m("P16", "... 10 L/min at least", RIG,
      "ramp_threshold_lpm: float = 10.0", "ramp_threshold_lpm: float = 20.0",
      f"{RULES}::test_a_move_of_more_than_1_percent_at_least_10_lpm_over_30_s_starts_the_sequence"),
    m("P17", "... over 30 s", RIG,
      "slow_window_s: float = 30.0", "slow_window_s: float = 60.0",
      f"{RULES}::test_a_creep_of_less_than_1_percent_per_30_s_is_watched_until_it_is_5_percent_away"),
    m("P18", "a flow more than 5 % from the last reference's flow starts the sequence", RIG,
      "operating_change_fraction: float = 0.05", "operating_change_fraction: float = 0.10",
      f"{RULES}::test_a_flow_5_percent_from_the_last_reference_starts_the_sequence"),
    m("P19", "a reference window ending on a still-moving flow starts another", RIG,
      "if still_moving:", "if False:",
      f"{RULES}::test_a_reference_window_that_ends_on_a_still_moving_flow_starts_another"),
    m("P20", "re-reference accepted within 0.1 bar of pressure", REFERENCE,
      "guard_pressure_bar: float = 0.1", "guard_pressure_bar: float = 0.2",
      f"{RULES}::test_a_plateau_offset_of_up_to_0_1_bar_of_pressure_is_accepted"),
    m("P21", "... the pressure guard in bar at the new flow", REFERENCE,
      "pressure = np.abs(mean[self._friction]) * to_bar", "pressure = np.abs(mean[self._friction])",
      f"{RULES}::test_the_pressure_guard_is_in_bar_at_the_new_flow"),
    m("P22", "re-reference accepted within 5 L/min + 2 % of the distance from calibration", REFERENCE,
      "guard_flow_lpm: float = 5.0", "guard_flow_lpm: float = 10.0",
      f"{RULES}::test_a_flow_offset_of_5_lpm_plus_2_percent_of_the_distance_from_calibration_is_accepted"),
    m("P23", "... + 2 % of the distance", REFERENCE,
      "guard_flow_fraction: float = 0.02", "guard_flow_fraction: float = 0.05",
      f"{RULES}::test_a_flow_offset_of_5_lpm_plus_2_percent_of_the_distance_from_calibration_is_accepted"),
    m("P24", "the guard is measured from the calibration, never the previous plateau", REFERENCE,
      "deviation = raw - (self.model.prediction(q_p) + self.drift)\n",
      "deviation = raw - (self.model.prediction(q_p) + self.drift + self.plateau)\n",
      f"{RULES}::test_the_guard_is_measured_from_the_calibration_never_from_the_previous_plateau"),
    m("P25", "drift tracked with a 20-minute average", REFERENCE,
      "drift_time_s: float = 1200.0", "drift_time_s: float = 600.0",
      f"{RULES}::test_drift_is_tracked_with_a_20_minute_average"),
    m("P26", "drift tracking halts while the 30 s average is beyond 3σ", REFERENCE,
      "pending_sigmas: float = 3.0", "pending_sigmas: float = 4.0",
      f"{RULES}::test_drift_tracking_halts_while_the_30_s_average_is_beyond_3_sigma"),
    Mutation("P27", "localization GLRT only on alarmed stretches, NaN elsewhere", DIAGNOSER, (
        ("wanted[key],\n                )", "None,\n                )"),
        ("**{k: np.where(alarmed, g, np.nan) for k, g in loc_g.items()}", "**loc_g"),
    ), (f"{DIAG}::test_localization_is_computed_only_while_alarmed",)),
    m("P28", "N_D = 150, N_I = 400 (stages 5, 8)", "drilldiag/pipeline/settings.py",
      "window_detection: int = 150", "window_detection: int = 100",
      f"{DIAG}::test_the_documented_defaults"),
    m("P28b", "min_window defaults to 0 (Known limits)", "drilldiag/pipeline/settings.py",
      "min_window: int = 0", "min_window: int = 5",
      f"{DIAG}::test_the_documented_defaults"),
    m("P29", "friction residuals in pressure terms at the current flow (reference)", REFERENCE,
      "s = np.asarray(self.theta_bar, dtype=float) / (q / self.q_bar) ** self.friction_exponent",
      "s = np.asarray(self.theta_bar, dtype=float)",
      f"{RULES}::test_friction_residuals_are_in_pressure_terms_at_the_current_flow"),
    m("P29b", "the flow residual scales with the pump flow, μ_Δq = c·q_p (reference)", REFERENCE,
      "mu[self.flow_channel] = self.dq_per_q * q_p", "mu[self.flow_channel] = self.dq_per_q * self.q_bar",
      f"{RULES}::test_the_flow_residual_follows_a_part_proportional_to_the_pump_flow"),
    m("P30", "lost circulation magnitude −Δq̂ (Magnitudes)", DECISION,
      "return float(-mean_change[flow] * ref.q_bar)",
      "return 2 * float(-mean_change[flow] * ref.q_bar)",
      "tests/pipeline/test_diagnoser.py::test_known_loss_is_detected_typed_located_and_sized"),
    m("P31", "gas influx magnitude +Δq̂ (Magnitudes)", DECISION,
      "return float(mean_change[flow] * ref.q_bar)",
      "return 2 * float(mean_change[flow] * ref.q_bar)",
      f"{DIAG}::test_a_gas_influx_is_sized_as_the_gain_in_flow"),
    m("P32", "adaptation hold only while the pump rate is changing (observer)",
      "drilldiag/estimation/observer.py",
      "not (pump_settling and abs(q_p - q_bit) > s.transient_flow_fraction * q_bit)",
      "not (abs(q_p - q_bit) > s.transient_flow_fraction * q_bit)",
      f"{DIAG}::test_a_plugging_is_sized_as_the_plugged_nozzle_area",
      f"{DIAG}::test_a_washout_is_sized_as_the_leak"),
    # ------------------------------------------------------------------ dashboard read-outs
    m("A1", "clustered false-alarm rate θ·P_FA·f_s·3600 (tuning read-outs)", READOUTS,
      "false_alarms_per_hour_clustered=clustered,",
      "false_alarms_per_hour_clustered=None if clustered is None else 10 * clustered,",
      f"{APP}::test_clustered_false_alarm_rate_uses_the_extremal_index_of_h0"),
    m("A1b", "... computed in the core", "drilldiag/detection/thresholds.py",
      "else extremal_index * per_sample_hour", "else 10 * extremal_index * per_sample_hour",
      f"{APP}::test_clustered_false_alarm_rate_uses_the_extremal_index_of_h0"),
    m("A1c", "... passed through the Engine's core seam", "app/engine.py",
      "None if rate.clustered is None else float(rate.clustered)",
      "None if rate.clustered is None else 10 * float(rate.clustered)",
      f"{APP}::test_clustered_false_alarm_rate_uses_the_extremal_index_of_h0"),
    m("A2", "per-window false-alarm rate P_FA·f_s·3600/N", "drilldiag/detection/thresholds.py",
      "per_window=per_sample_hour / window,", "per_window=per_sample_hour / window * 10,",
      f"{APP}::test_false_alarms_per_hour_the_papers_way"),
    m("A3", "a year of continuous monitoring, 8766 h", READOUTS,
      "HOURS_PER_YEAR = 8766.0", "HOURS_PER_YEAR = 8760.0",
      f"{APP}::test_false_alarms_per_hour_the_papers_way"),
    m("A4", "H0 band mean ± 3σ: σ of the estimates under H0 (the calibration's h0_band record)",
      CALIBRATION,
      "band[c] = (float(np.nanmean(h0_values)), float(np.nanstd(h0_values)))",
      "band[c] = (float(np.nanmean(h0_values)), float(1.5 * np.nanstd(h0_values)))",
      f"{APP}::test_h0_band_is_the_mean_and_deviation_of_the_h0_samples"),
    m("A4b", "... drawn as mean ± 3σ in the review's parameter figure", "app/figures/review.py",
      "H0_BAND_SIGMAS = 3.0", "H0_BAND_SIGMAS = 2.0",
      "tests/app/test_dashboard_figures.py::test_parameters_figure_has_h0_bands_and_the_actual_incident"),
    m("A4c", "... over the H0 samples of the calibration interval only", CALIBRATION,
      "estimates[c].to_numpy(dtype=float)[in_h0]", "estimates[c].to_numpy(dtype=float)",
      f"{APP}::test_h0_band_is_the_mean_and_deviation_of_the_h0_samples"),
)  # fmt: skip


def _apply(mutation: Mutation) -> str:
    path = ROOT / mutation.path
    original = path.read_text(encoding="utf-8")
    text = original
    for old, new in mutation.edits:
        count = text.count(old)
        if count != 1:
            raise SystemExit(
                f"{mutation.key}: {old!r} occurs {count} times in {mutation.path}; update the tool"
            )
        text = text.replace(old, new)
    path.write_text(text, encoding="utf-8")
    return original


def run(mutation: Mutation) -> bool:
    """True when the guarding tests fail with the rule broken."""
    original = _apply(mutation)
    try:
        result = subprocess.run(
            [sys.executable, "-m", "pytest", *PYTEST_OPTIONS, *mutation.tests],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
    finally:
        (ROOT / mutation.path).write_text(original, encoding="utf-8")
    return result.returncode == 1  # 1: tests failed; other codes are usage or collection errors


def main(argv: list[str]) -> int:
    chosen = [m for m in MUTATIONS if not argv or argv == ["--list"] or m.key in argv]
    escaped = []
    for mutation in chosen:
        if argv == ["--list"]:
            print(f"{mutation.key}\t{mutation.rule}\t{mutation.path}\t{', '.join(mutation.tests)}")
            continue
        caught = run(mutation)
        print(f"{mutation.key:5} {'caught ' if caught else 'ESCAPED'} {mutation.rule}", flush=True)
        if not caught:
            escaped.append(mutation.key)
    if escaped:
        print(f"escaped: {' '.join(escaped)}")
    return 1 if escaped else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
