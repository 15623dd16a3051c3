/* Types shared by the core modules. */
#ifndef WMR_TYPES_H
#define WMR_TYPES_H

/* A body-velocity command or measurement: u forward (m/s), w counter-clockwise (rad/s). */
typedef struct {
    float u;
    float w;
} wmr_body_vel_t;

/* Wheel speeds in rad/s, positive when the wheel drives the robot forward. */
typedef struct {
    float left;
    float right;
} wmr_wheel_speeds_t;

/* Wheel geometry: wheel radius r and track d (wheel to wheel), both metres, both > 0. */
typedef struct {
    float wheel_radius;
    float track;
} wmr_geometry_t;

#endif
