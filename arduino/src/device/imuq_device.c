/* The device application (firmware/app) as a library call for Arduino sketches. */
#include "imuq_device.h"

#include "app.h"

static app_t g_app;

void imuq_device_run(void)
{
    app_run(&g_app);
    for (;;) {
    }
}
