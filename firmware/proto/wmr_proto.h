/* The wmr wire protocol: include this one header. */
#ifndef WMR_PROTO_H
#define WMR_PROTO_H

#include "wmr_cobs.h"
#include "wmr_crc32c.h"
#include "wmr_frame.h"
#include "wmr_messages.h"
#include "wmr_params.h"

#endif /* WMR_PROTO_H */
