/* The whole analysis of Sec. 3 (spectrum and mask, envelope and fault lines, three marker sets,
 * envelope order spectra) in one call, on the paper's reference case generated in memory; prints
 * the key numbers and the summary JSON (the one rebsim analyze writes).
 * Build: cc analyze.c $(pkg-config --cflags --libs rebsim)
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <stdlib.h>

#include <rebsim/rebsim.h>

int main(void)
{
    reb_gen_config g = reb_gen_config_default(); /* 25 kHz, 1 s, 1000 rpm +/- 5.5 Hz, BPFO 4.88 */
    double *pulse = NULL, *x = NULL, *marker = NULL, *speed = NULL;
    size_t n_pulse = 0, n = 0, n_imp = 0;
    reb_synth *s = NULL;
    reb_pipeline *p = NULL;
    char *summary = NULL;
    int rc = reb_pulse_builtin(g.fs_hz, &pulse, &n_pulse); /* SYNTHETIC stand-in pulse */
    if (rc == REB_OK) rc = reb_synth_create(&s, &g, pulse, n_pulse);
    if (rc == REB_OK) {
        n = reb_synth_length(s);
        x = malloc(n * sizeof *x), marker = malloc(n * sizeof *marker), speed = malloc(n * sizeof *speed);
        rc = x && marker && speed ? reb_synth_run(s, x, marker, speed, NULL, 0, &n_imp) : REB_ENOMEM;
    }
    /* the analysis: configuration, inputs, one run */
    reb_pipeline_config cfg = reb_pipeline_config_default(g.fs_hz);
    cfg.fault.order = g.impacts.order;
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = x, in.n = n, in.unit = "g";
    in.marker_array = marker;                  /* pre-generated markers */
    in.speed_hz = in.true_speed_hz = speed;    /* shaft and bearing-rate markers, and the truth */
    in.pulse = pulse, in.n_pulse = n_pulse;    /* the spectral mask */
    if (rc == REB_OK) rc = reb_pipeline_create(&p, &cfg);
    if (rc == REB_OK) rc = reb_pipeline_run(p, &in);
    if (rc == REB_OK) rc = reb_pipeline_summary_json(p, NULL, &summary);
    if (rc == REB_OK) {
        const reb_pipeline_report *r = reb_pipeline_report_get(p);
        for (size_t k = 0; k < r->n_sets; k++)
            printf("%-12s %3zu markers: order line at %.3f, sharpness %.3f\n", r->sets[k].label, r->sets[k].markers,
                   r->sets[k].fault_orders[0].peak, r->sets[k].fault_orders[0].sharpness);
        fputs(summary, stdout);
    } else {
        fprintf(stderr, "error: %s\n", reb_last_error());
    }
    reb_free(summary);
    reb_pipeline_destroy(p);
    reb_synth_destroy(s);
    free(pulse);
    free(x);
    free(marker);
    free(speed);
    return rc == REB_OK ? 0 : 1;
}
