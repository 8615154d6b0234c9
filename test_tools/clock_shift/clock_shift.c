/* A step of one process's wall clock, for test/test_faults.py.
 *
 * Preloaded (LD_PRELOAD) into a process, it adds a shift to every CLOCK_REALTIME reading the
 * process takes through libc's clock_gettime, gettimeofday and time: ROS time (rcutils), Python's
 * time.time() and std::chrono::system_clock in Fast DDS. The shift is an int64 of nanoseconds in
 * the file named by RUS_CLOCK_SHIFT_FILE, mapped shared, so the test steps the clock by writing
 * it while the process runs. The steady clocks (CLOCK_MONOTONIC, CLOCK_BOOTTIME) are left alone,
 * as a step of the system clock leaves them. What it does not shift: the kernel's own absolute
 * CLOCK_REALTIME waits (a real step moves those too; rclpy's and Fast DDS's timers wait on the
 * steady clock).
 *
 *   cc -shared -fPIC -O2 -o libclock_shift.so clock_shift.c -ldl
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

static int (*real_clock_gettime)(clockid_t, struct timespec *);
static volatile const int64_t *shift_ns;
static pthread_once_t once = PTHREAD_ONCE_INIT;

static void init(void) {
  real_clock_gettime = (int (*)(clockid_t, struct timespec *))dlsym(RTLD_NEXT, "clock_gettime");
  const char *path = getenv("RUS_CLOCK_SHIFT_FILE");
  if (path == NULL) return;
  int fd = open(path, O_RDONLY);
  if (fd < 0) return;
  void *m = mmap(NULL, sizeof(int64_t), PROT_READ, MAP_SHARED, fd, 0);
  close(fd);
  if (m != MAP_FAILED) shift_ns = (volatile const int64_t *)m;
}

static void shifted(struct timespec *ts) {
  if (shift_ns == NULL) return;
  int64_t t = (int64_t)ts->tv_sec * 1000000000LL + ts->tv_nsec + *shift_ns;
  ts->tv_sec = (time_t)(t / 1000000000LL);
  ts->tv_nsec = (long)(t % 1000000000LL);
  if (ts->tv_nsec < 0) {
    ts->tv_nsec += 1000000000L;
    ts->tv_sec -= 1;
  }
}

int clock_gettime(clockid_t id, struct timespec *ts) {
  pthread_once(&once, init);
  int r = real_clock_gettime(id, ts);
  if (r == 0 && (id == CLOCK_REALTIME || id == CLOCK_REALTIME_COARSE)) shifted(ts);
  return r;
}

int gettimeofday(struct timeval *restrict tv, void *restrict tz) {
  (void)tz;
  struct timespec ts;
  int r = clock_gettime(CLOCK_REALTIME, &ts);
  if (r == 0) {
    tv->tv_sec = ts.tv_sec;
    tv->tv_usec = ts.tv_nsec / 1000;
  }
  return r;
}

time_t time(time_t *out) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  if (out != NULL) *out = ts.tv_sec;
  return ts.tv_sec;
}
