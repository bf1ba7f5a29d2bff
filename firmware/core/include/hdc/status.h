/* Error codes of the control core: every rejected configuration or input names its reason. */
#ifndef HDC_STATUS_H
#define HDC_STATUS_H

typedef enum {
    HDC_OK = 0,
    HDC_E_NULL = 1,            /* a required pointer was NULL */
    HDC_E_NOT_FINITE = 2,      /* a parameter or input is NaN or infinite */
    HDC_E_TS = 3,              /* task period Ts outside (0, 1] s */
    HDC_E_JOINT_RATIO = 4,     /* joint/task rate ratio outside [1, 1000] */
    HDC_E_TASK_DELAY = 5,      /* task output delay outside [0, joint_ratio] joint ticks */
    HDC_E_ARM = 6,             /* arm kind unknown or its lengths/masses out of range */
    HDC_E_SURFACE = 7,         /* surface kind unknown, radius <= 0, zero normal, ... */
    HDC_E_SELECTION = 8,       /* force/velocity selection invalid for this task dimension */
    HDC_E_K_STAR = 9,          /* equivalent contact stiffness k* <= 0 */
    HDC_E_FORCE_GAINS = 10,    /* force-loop gains invalid (e.g. m_d <= 0, d_d < 0) */
    HDC_E_VELOCITY_GAINS = 11, /* velocity-loop gains invalid */
    HDC_E_RHO = 12,            /* sliding-mode amplitude rho_i < 0 */
    HDC_E_BOUNDARY_LAYER = 13, /* boundary-layer width phi_i < 0 */
    HDC_E_B0 = 14,             /* nominal inertia B0_ii <= 0 */
    HDC_E_TORQUE_LIMIT = 15,   /* torque saturation <= 0 */
    HDC_E_NOMINAL_MODEL = 16,  /* unknown nominal model choice */
    HDC_E_SINGULARITY = 17,    /* singularity-damping parameters invalid */
    HDC_E_LAW = 18,            /* unknown task-law choice */
    HDC_E_INTEGRAL_LIMIT = 19, /* integral clamp < 0 */
    HDC_E_RETUNE = 20,         /* a running controller may not change rates, structure or model */
    HDC_E_SUPERVISION = 21,    /* a drive supervision limit outside its table range (older
                                * drives; this one names the limit, below) */
    HDC_E_TORQUE_WIRE = 22,    /* torque saturation above the TORQUE_CMD range (655 N m) */
    HDC_E_MEAS_HOLD_MAX = 23,  /* the drive's supervision limits outside their table ranges */
    HDC_E_FORCE_MAX_AGE = 24,
    HDC_E_SETPOINT_MAX_AGE = 25,
    HDC_E_SYNC_TIMEOUT = 26,
    HDC_E_START_TIMEOUT = 27,
    HDC_E_DRIVE_JOINTS = 28    /* the drive's frames carry exactly two joints */
} hdc_status;

/* A short English name of the code, for logs and the console. Never NULL. */
const char *hdc_status_name(hdc_status status);

#endif
