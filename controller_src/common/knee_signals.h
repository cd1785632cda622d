/* Signal conditioning shared by the knee controllers: first-order filters, a filtered
 * derivative of a sampled signal, and "condition held for a duration" timers. */
#ifndef KNEE_SIGNALS_H
#define KNEE_SIGNALS_H

/* A sampled signal low-pass filtered, and the low-pass filtered backward difference of that. */
typedef struct {
    double value; /* filtered signal */
    double rate;  /* filtered derivative, unit of value per second */
} FilteredRate;

/* Gain of the exact zero-order-hold discretization of 1/(1 + s/(2*pi*f)) at sample period h. */
double lowpass_gain(double cutoff_hz, double h);
void filtered_rate_reset(FilteredRate *f, double sample);
void filtered_rate_update(FilteredRate *f, double sample, double h, double value_cutoff_hz, double rate_cutoff_hz);

/* Counts whole samples since a condition became true (0 at the first true sample). */
typedef struct {
    int active;
    int samples;
} DurationTimer;

void duration_update(DurationTimer *timer, int condition);
/* True when the condition has held for longer than threshold seconds. */
int duration_exceeds(const DurationTimer *timer, double h, double threshold);

#endif
