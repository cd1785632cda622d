#include "knee_signals.h"

#include <math.h>

static const double PI = 3.14159265358979323846;

double lowpass_gain(double cutoff_hz, double h) { return 1.0 - exp(-2.0 * PI * cutoff_hz * h); }

void filtered_rate_reset(FilteredRate *f, double sample) {
    f->value = sample;
    f->rate = 0.0;
}

void filtered_rate_update(FilteredRate *f, double sample, double h, double value_cutoff_hz, double rate_cutoff_hz) {
    double previous = f->value;
    f->value += lowpass_gain(value_cutoff_hz, h) * (sample - f->value);
    f->rate += lowpass_gain(rate_cutoff_hz, h) * ((f->value - previous) / h - f->rate);
}

void duration_update(DurationTimer *timer, int condition) {
    if (!condition) {
        timer->active = 0;
        timer->samples = 0;
    } else if (timer->active) {
        timer->samples++;
    } else {
        timer->active = 1;
        timer->samples = 0;
    }
}

int duration_exceeds(const DurationTimer *timer, double h, double threshold) {
    /* Durations are whole samples; the margin keeps n*h == threshold on the "not yet" side. */
    return timer->active && (double)timer->samples * h > threshold + 1e-9 * h;
}
