# The wmr codec sources a firmware build links (include this file from firmware/Makefile):
#   include $(WMR_PROTO_DIR)/sources.mk   with WMR_PROTO_DIR set to this folder first
# Add -I$(WMR_PROTO_DIR) and compile $(WMR_PROTO_SRCS); include "wmr_proto.h".
# wmr_reflect.c is test support (field names), so it is not listed.
WMR_PROTO_DIR ?= $(dir $(lastword $(MAKEFILE_LIST)))
WMR_PROTO_SRCS := $(addprefix $(WMR_PROTO_DIR),wmr_cobs.c wmr_crc32c.c wmr_frame.c \
                  wmr_messages.c wmr_params.c)
WMR_PROTO_HDRS := $(wildcard $(WMR_PROTO_DIR)*.h)
