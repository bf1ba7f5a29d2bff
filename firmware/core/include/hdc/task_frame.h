/* The task frame of eq. (3) at the contact point and the task-space errors of eqs. (4)-(5).
 *
 * Planar task space: axis 0 is the surface tangent t, axis 1 the surface normal n, which points
 * from the surface towards the arm (so a pressing contact force, environment on robot, is
 * positive along n, and the sensor's deflection beta along n is negative when pressed:
 * F_c = -k* beta as in Section 4.2.2). R = [t^T; n^T]. For circles t points counter-clockwise
 * around the centre; for a line t = n rotated by +90 degrees. */
#ifndef HDC_TASK_FRAME_H
#define HDC_TASK_FRAME_H

#include <stdbool.h>
#include <stdint.h>

#include "hdc/real.h"
#include "hdc/status.h"

typedef enum {
    HDC_TASK_AXIS_TANGENT = 0,
    HDC_TASK_AXIS_NORMAL = 1
} hdc_task_axis;

typedef enum {
    HDC_SURFACE_CIRCLE = 0,
    HDC_SURFACE_LINE = 1
} hdc_surface_kind;

typedef enum {
    HDC_SIDE_OUTSIDE = 0, /* the arm is outside the circle, pushing towards its centre */
    HDC_SIDE_INSIDE = 1   /* the arm is inside, pushing outwards */
} hdc_surface_side;

typedef struct {
    hdc_surface_kind kind;
    real_t centre[2];    /* circle */
    real_t radius;       /* circle, m */
    hdc_surface_side side;
    real_t point[2];     /* line: a point on it */
    real_t normal[2];    /* line: its normal towards the arm (normalised on use) */
} hdc_surface;

typedef struct {
    real_t contact[2];  /* closest surface point to the tip */
    real_t tangent[2];  /* t, first row of R */
    real_t normal[2];   /* n, second row of R */
    /* Signed curvature of the normal field at the tip: n-dot = kappa (t.v) t and
     * t-dot = -kappa (t.v) n, which is what R-dot r-dot in eq. (9) needs. */
    real_t curvature;
    real_t gap;         /* signed distance of the tip from the surface along n, m */
} hdc_task_frame;

hdc_status hdc_surface_validate(const hdc_surface *surface);

/* The frame at the surface point nearest to the tip p (base frame). Returns HDC_E_SURFACE if
 * the tip is at the centre of a circle, where the normal is undefined (frame left unchanged). */
hdc_status hdc_task_frame_compute(const hdc_surface *surface, const real_t tip[2],
                                  hdc_task_frame *frame);

/* x_task = R x_base and x_base = R^T x_task for planar vectors. */
void hdc_task_frame_to_task(const hdc_task_frame *frame, const real_t base[2], real_t task[2]);
void hdc_task_frame_to_base(const hdc_task_frame *frame, const real_t task[2], real_t base[2]);

/* R-dot r-dot of eq. (7) for a tip velocity v in the base frame, in task components. */
void hdc_task_frame_rotation_rate_term(const hdc_task_frame *frame, const real_t v_base[2],
                                       real_t term[2]);

/* Eqs. (4)-(5): with Sigma the force-axis selection (bit i set: task axis i is force
 * controlled), force_error = Sigma (F_d - R F_m) and velocity_error = (I - Sigma)(v_d - R v),
 * entries of the other kind set to zero. */
void hdc_task_errors(uint8_t force_axes, unsigned task_dim, const real_t f_desired[],
                     const real_t f_task[], const real_t v_desired[], const real_t v_task[],
                     real_t force_error[], real_t velocity_error[]);

#endif
