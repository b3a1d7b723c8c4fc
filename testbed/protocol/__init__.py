"""The testbed's UDP protocol: one codec for every process (byte-level spec: ``docs/protocol.md``).

Import from here: ``from testbed.protocol import CommandMsg, decode, ProtocolError``.
"""

from testbed.protocol.codec import *  # noqa: F401,F403
from testbed.protocol.codec import __all__ as _codec_all
from testbed.protocol.errors import (
    ERROR_KINDS,
    CountError,
    FieldValueError,
    LengthError,
    MagicError,
    MocapError,
    ProtocolError,
    UnknownTypeError,
    VersionError,
)

__all__ = [*_codec_all, "ERROR_KINDS", "CountError", "FieldValueError", "LengthError", "MagicError",
           "MocapError", "UnknownTypeError", "VersionError"]
