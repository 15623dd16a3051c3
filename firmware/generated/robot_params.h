/* Generated from robot file table2 (built-in table2.toml) by host-tool export --robot;
 * do not edit, regenerate. The firmware's compiled-in robot parameters (protocol names),
 * the defaults protocol/wmr.toml leaves to the robot file (app/control/app_main.c applies
 * them at boot; BUILD_INFO reports the name and hash). */
#ifndef WMR_GENERATED_ROBOT_PARAMS_H
#define WMR_GENERATED_ROBOT_PARAMS_H

#include "wmr_params.h"

#define WMR_ROBOT_NAME "table2"
#define WMR_ROBOT_FILE_HASH 0x0B746613u /* SHA-256 of the file's text, first 4 bytes LE */

static inline void wmr_robot_params_defaults(wmr_params_t *params)
{
    params->a = 0.20000000298023224f;
    params->wheel_radius = 0.05000000074505806f;
    params->track = 0.30000001192092896f;
    params->counts_per_rev = 1320u;
    params->u_max = 1.75f;
    params->w_max = 1.75f;
    params->du_max = 0.0f;
    params->dw_max = 0.0f;
    params->pd_kp = 0.0f;
    params->pd_kd = 0.0f;
    params->pd_kff = 0.02500000037252903f;
}

#endif
