#include "hdc/task_frame.h"

#include <stddef.h>

hdc_status hdc_surface_validate(const hdc_surface *surface)
{
    if (surface == NULL) {
        return HDC_E_NULL;
    }
    switch (surface->kind) {
    case HDC_SURFACE_CIRCLE:
        if (!hdc_is_finite(surface->centre[0]) || !hdc_is_finite(surface->centre[1])
            || !hdc_is_finite(surface->radius)) {
            return HDC_E_NOT_FINITE;
        }
        if ((surface->radius <= HDC_R(0.0))
            || ((surface->side != HDC_SIDE_OUTSIDE) && (surface->side != HDC_SIDE_INSIDE))) {
            return HDC_E_SURFACE;
        }
        return HDC_OK;
    case HDC_SURFACE_LINE:
        if (!hdc_is_finite(surface->point[0]) || !hdc_is_finite(surface->point[1])
            || !hdc_is_finite(surface->normal[0]) || !hdc_is_finite(surface->normal[1])) {
            return HDC_E_NOT_FINITE;
        }
        if (((surface->normal[0] * surface->normal[0]) + (surface->normal[1] * surface->normal[1]))
            < HDC_R(1e-12)) {
            return HDC_E_SURFACE;
        }
        return HDC_OK;
    default:
        return HDC_E_SURFACE;
    }
}

hdc_status hdc_task_frame_compute(const hdc_surface *surface, const real_t tip[2],
                                  hdc_task_frame *frame)
{
    real_t n0;
    real_t n1;
    if (surface->kind == HDC_SURFACE_CIRCLE) {
        const real_t dx = tip[0] - surface->centre[0];
        const real_t dy = tip[1] - surface->centre[1];
        const real_t rho = hdc_sqrt((dx * dx) + (dy * dy));
        real_t u0;
        real_t u1;
        real_t sgn;
        if (!(rho > (HDC_R(1e-9) * surface->radius))) {
            return HDC_E_SURFACE;
        }
        u0 = dx / rho;
        u1 = dy / rho;
        sgn = (surface->side == HDC_SIDE_OUTSIDE) ? HDC_R(1.0) : HDC_R(-1.0);
        n0 = sgn * u0;
        n1 = sgn * u1;
        frame->contact[0] = surface->centre[0] + (surface->radius * u0);
        frame->contact[1] = surface->centre[1] + (surface->radius * u1);
        frame->tangent[0] = -u1; /* counter-clockwise around the centre */
        frame->tangent[1] = u0;
        frame->curvature = sgn / rho;
        frame->gap = sgn * (rho - surface->radius);
    } else {
        const real_t len = hdc_sqrt((surface->normal[0] * surface->normal[0])
                                     + (surface->normal[1] * surface->normal[1]));
        real_t d;
        n0 = surface->normal[0] / len;
        n1 = surface->normal[1] / len;
        d = ((tip[0] - surface->point[0]) * n0) + ((tip[1] - surface->point[1]) * n1);
        frame->contact[0] = tip[0] - (d * n0);
        frame->contact[1] = tip[1] - (d * n1);
        frame->tangent[0] = -n1;
        frame->tangent[1] = n0;
        frame->curvature = HDC_R(0.0);
        frame->gap = d;
    }
    frame->normal[0] = n0;
    frame->normal[1] = n1;
    return HDC_OK;
}

void hdc_task_frame_to_task(const hdc_task_frame *frame, const real_t base[2], real_t task[2])
{
    const real_t b0 = base[0];
    const real_t b1 = base[1];
    task[HDC_TASK_AXIS_TANGENT] = (frame->tangent[0] * b0) + (frame->tangent[1] * b1);
    task[HDC_TASK_AXIS_NORMAL] = (frame->normal[0] * b0) + (frame->normal[1] * b1);
}

void hdc_task_frame_to_base(const hdc_task_frame *frame, const real_t task[2], real_t base[2])
{
    const real_t t = task[HDC_TASK_AXIS_TANGENT];
    const real_t n = task[HDC_TASK_AXIS_NORMAL];
    base[0] = (frame->tangent[0] * t) + (frame->normal[0] * n);
    base[1] = (frame->tangent[1] * t) + (frame->normal[1] * n);
}

void hdc_task_frame_rotation_rate_term(const hdc_task_frame *frame, const real_t v_base[2],
                                       real_t term[2])
{
    real_t v[2];
    hdc_task_frame_to_task(frame, v_base, v);
    /* d/dt (R v) - R v-dot = [t-dot . v; n-dot . v] */
    term[HDC_TASK_AXIS_TANGENT] = -frame->curvature * v[0] * v[1];
    term[HDC_TASK_AXIS_NORMAL] = frame->curvature * v[0] * v[0];
}

void hdc_task_errors(uint8_t force_axes, unsigned task_dim, const real_t f_desired[],
                     const real_t f_task[], const real_t v_desired[], const real_t v_task[],
                     real_t force_error[], real_t velocity_error[])
{
    unsigned i;
    for (i = 0U; i < task_dim; ++i) {
        if ((force_axes & (1U << i)) != 0U) {
            force_error[i] = f_desired[i] - f_task[i];  /* eq. (4) */
            velocity_error[i] = HDC_R(0.0);
        } else {
            force_error[i] = HDC_R(0.0);
            velocity_error[i] = v_desired[i] - v_task[i]; /* eq. (5) */
        }
    }
}
