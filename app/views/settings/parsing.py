"""What the panel receives, checked: settings from its fields and the bytes of an upload."""

from __future__ import annotations

import base64
import binascii

from drilldiag.errors import ConfigError, LogError
from drilldiag.pipeline.settings import DiagnoserSettings

UPLOAD_LIMIT_MB = 10
UPLOAD_LIMIT_BYTES = UPLOAD_LIMIT_MB * 1024 * 1024


def parse_settings(
    window_detection, window_localization, p_fa_detection, p_fa_localization, detector, isolation
) -> DiagnoserSettings:
    """DiagnoserSettings from the page's fields; a wrong field raises ConfigError naming it."""

    def number(value, label: str, kind):
        try:
            parsed = kind(float(value)) if kind is int else float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{label} must be a number, got {value!r}") from None
        if kind is int and parsed != float(value):
            raise ConfigError(f"{label} must be a whole number of samples, got {value!r}")
        return parsed

    return DiagnoserSettings(
        window_detection=number(window_detection, "Window N_D", int),
        window_localization=number(window_localization, "Window N_I", int),
        p_fa_detection=number(p_fa_detection, "P_FA,D", float),
        p_fa_localization=number(p_fa_localization, "P_FA,I", float),
        detector=detector,
        isolation=isolation,
    )


def decode_upload(contents: str, filename: str) -> bytes:
    """Bytes of a dcc.Upload data URL, with the size limit enforced here too (the browser's is silent)."""
    try:
        data = base64.b64decode(contents.split(",", 1)[1], validate=True)
    except (IndexError, ValueError, binascii.Error):
        raise LogError(f"{filename}: the upload arrived damaged; try again") from None
    if len(data) > UPLOAD_LIMIT_BYTES:
        raise LogError(
            f"{filename} is {len(data) / 1048576:.1f} MB; the upload limit is {UPLOAD_LIMIT_MB} MB "
            "(put bigger logs in the server's sample folder)"
        )
    return data
