"""The wmr wire protocol: generated messages (messages.py, params.py from protocol/wmr.toml)
over the hand-written framing runtime (cobs, crc, framing: they import nothing generated), bound
together in wire.py. ProtocolError is the only exception it raises."""

from .cobs import cobs_decode, cobs_encode
from .crc import crc32c
from .errors import ProtocolError
from .wire import (
    FRAME_WIRE_MAX,
    DecoderStats,
    Frame,
    FrameDecoder,
    FrameEncoder,
    decode_frame,
    encode_frame,
    encode_raw_frame,
)
from .messages import (
    DEFINITION_HASH,
    MAX_PAYLOAD,
    MESSAGES,
    MESSAGES_BY_NAME,
    PROTOCOL_VERSION,
    Ack,
    BuildInfo,
    BuildInfoRequest,
    Controller,
    ErrorCode,
    Estop,
    EstopAction,
    FaultFlags,
    Heartbeat,
    HostHeartbeat,
    HilActuator,
    HilSensor,
    Message,
    Mode,
    Nack,
    ParamGet,
    ParamSet,
    ParamType,
    ParamValue,
    PathKind,
    RefPoses,
    RefSample,
    Telemetry,
    TrackStart,
    TrackStop,
    VelocityCmd,
    Version,
    VersionRequest,
)
from .params import (
    PARAM_ID_ALL,
    PARAMS,
    PARAMS_BY_ID,
    PARAMS_BY_NAME,
    ParamSpec,
    check_param,
    default_params,
    lookup_param,
    param_check_code,
)
from .version import check_version, our_version

__all__ = [name for name in dir() if not name.startswith("_")]
