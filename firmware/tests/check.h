/* A tiny assertion harness: CHECK* record a failure with its place and carry on, so one run
 * shows every broken property. check.c keeps the tally; each test program's main ends in
 * check_summary (non-zero on a failure). */
#ifndef CHECK_H
#define CHECK_H

#include <stdbool.h>

void check_record(bool ok, const char *file, int line, const char *what);
void check_near_record(double got, double want, double tol, const char *file, int line,
                       const char *what);

/* Checks so far and how many failed (check.c). */
int check_count(void);
int check_failures(void);

/* Print the tally, "NAME: N checks, F failed", and return the exit status: 0 when none failed. */
int check_summary(const char *name);

#define CHECK(cond) check_record((cond), __FILE__, __LINE__, #cond)
#define CHECK_NEAR(got, want, tol) \
    check_near_record((double)(got), (double)(want), (double)(tol), __FILE__, __LINE__, #got)

/* The suites (one per core module) */
void test_kinematic(void);
void test_limiter(void);
void test_expiry(void);
void test_wheels(void);
void test_odometry(void);
void test_paths(void);
void test_ring(void);
void test_text(void);
void test_param_record(void);
void test_nn_gains(void);
void test_mrac(void);
void test_proposed_ctl(void);
void test_proposed_ctl_phases(void);
void test_math(void);
void test_atan2(void);
void test_fmod_two_pi(void);
void test_ceil_u32(void);

#endif
