/* decode_candump: reads `candump -l` lines on stdin, prints the VIO frames decoded with vio_can.h.
 *
 *   candump -l vcan0 ... ; vio-can-decode-candump [--base 0x300] < candump-2024-01-01_000000.log
 *
 * One output line per VIO frame: "<time> <message> <signal>=<value> ...", NaN for invalid values;
 * other identifiers are counted, bad lines reported on stderr with their line number. A summary
 * line "summary: lines=.. vio_frames=.. other_frames=.. bad_lines=.. epochs=.. seq_gaps=.." ends
 * the output. Exit status 0, or 1 when a line could not be parsed.
 *
 * A C99 consumer of the header, as an MCU program would be, and a test tool of the tree. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vio_can.h"

static int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

struct frame {
  char time[32];
  unsigned long id;
  bool fd;
  unsigned len;
  uint8_t data[64];
};

/* "(1436509052.249713) vcan0 301#0011223344556677" or "... 310##1<data>"; 0 on success. */
static int parse_line(const char *line, struct frame *f) {
  const char *p = line;
  const char *close;
  const char *hash;
  char *end;
  size_t n;
  if (*p != '(') return -1;
  close = strchr(p, ')');
  if (close == NULL || VIO_CAN_CAST(size_t, close - p) >= sizeof f->time) return -1;
  n = VIO_CAN_CAST(size_t, close - p - 1);
  memcpy(f->time, p + 1, n);
  f->time[n] = '\0';
  p = close + 1;
  while (*p == ' ') ++p;
  while (*p != '\0' && *p != ' ') ++p; /* interface */
  while (*p == ' ') ++p;
  hash = strchr(p, '#');
  if (hash == NULL || hash == p || hash - p > 8) return -1;
  f->id = strtoul(p, &end, 16);
  if (end != hash) return -1;
  p = hash + 1;
  f->fd = false;
  if (*p == '#') {
    f->fd = true;
    if (hex_value(p[1]) < 0) return -1;
    p += 2;
  }
  f->len = 0;
  while (hex_value(p[0]) >= 0) {
    const int hi = hex_value(p[0]);
    const int lo = hex_value(p[1]);
    if (lo < 0 || f->len >= (f->fd ? 64u : 8u)) return -1;
    f->data[f->len++] = VIO_CAN_CAST(uint8_t, hi * 16 + lo);
    p += 2;
  }
  while (*p == ' ' || *p == '\r' || *p == '\n') ++p;
  return *p == '\0' ? 0 : -1;
}

static const char *status_name(unsigned s) {
  static const char *const names[] = {"initialising", "tracking", "inertial_only", "lost"};
  return s < 4u ? names[s] : "reserved";
}

/* An epoch starts with the first frame of a new Seq that carries the time (State or PoseFD; with
 * both on the bus they share the Seq). */
static void note_epoch(unsigned seq, int *last_seq, unsigned long *epochs, unsigned long *gaps) {
  if (*last_seq >= 0 && seq == VIO_CAN_CAST(unsigned, *last_seq)) return;
  if (*last_seq >= 0 && seq != VIO_CAN_CAST(unsigned, (*last_seq + 1) & 0xFF)) ++*gaps;
  *last_seq = VIO_CAN_CAST(int, seq);
  ++*epochs;
}

int main(int argc, char **argv) {
  unsigned long base = VIO_CAN_BASE_ID_DEFAULT;
  char line[512];
  unsigned long lines = 0, vio = 0, other = 0, bad = 0, epochs = 0, gaps = 0;
  int last_seq = -1;
  if (argc == 3 && strcmp(argv[1], "--base") == 0) {
    base = strtoul(argv[2], NULL, 0);
  } else if (argc != 1) {
    fprintf(stderr, "usage: %s [--base 0x300] < candump.log\n", argv[0]);
    return 2;
  }
  while (fgets(line, sizeof line, stdin) != NULL) {
    struct frame f;
    unsigned long off;
    ++lines;
    if (line[0] == '\n' || line[0] == '\0') continue;
    if (parse_line(line, &f) != 0) {
      fprintf(stderr, "stdin:%lu: not a candump -l line (expected '(sec.usec) iface id#data')\n", lines);
      ++bad;
      continue;
    }
    memset(f.data + f.len, 0, sizeof f.data - f.len);
    off = f.id - base;
    if (f.id < base || (f.fd ? off != VIO_CAN_OFFSET_POSE_FD : off > VIO_CAN_OFFSET_WHEEL_SPEED) ||
        (!f.fd && off == VIO_CAN_OFFSET_POSE_FD)) {
      ++other;
      continue;
    }
    ++vio;
    printf("%s ", f.time);
    switch (off) {
      case VIO_CAN_OFFSET_STATE: {
        struct vio_can_state m;
        vio_can_state_decode(f.data, &m);
        printf("VIO_State seq=%u timestamp_us=%llu status=%s imu_only=%d reset_counter=%u saturated=%d\n", m.seq,
               VIO_CAN_CAST(unsigned long long, m.timestamp_us), status_name(m.status), m.imu_only ? 1 : 0,
               m.reset_counter, m.saturated ? 1 : 0);
        note_epoch(m.seq, &last_seq, &epochs, &gaps);
        break;
      }
      case VIO_CAN_OFFSET_POSITION_X: {
        struct vio_can_position_x m;
        vio_can_position_x_decode(f.data, &m);
        printf("VIO_PositionX seq=%u position_x_m=%.3f position_sigma_m=%.3f tracked_features=%u\n", m.seq,
               m.position_x_m, m.position_sigma_m, m.tracked_features);
        break;
      }
      case VIO_CAN_OFFSET_POSITION_Y: {
        struct vio_can_position_y m;
        vio_can_position_y_decode(f.data, &m);
        printf("VIO_PositionY seq=%u position_y_m=%.3f yaw_sigma_deg=%.2f inliers=%u\n", m.seq, m.position_y_m,
               m.yaw_sigma_deg, m.inliers);
        break;
      }
      case VIO_CAN_OFFSET_POSITION_Z: {
        struct vio_can_position_z m;
        vio_can_position_z_decode(f.data, &m);
        printf("VIO_PositionZ seq=%u position_z_m=%.3f roll_pitch_sigma_deg=%.2f\n", m.seq, m.position_z_m,
               m.roll_pitch_sigma_deg);
        break;
      }
      case VIO_CAN_OFFSET_ORIENTATION: {
        struct vio_can_orientation m;
        vio_can_orientation_decode(f.data, &m);
        printf("VIO_Orientation seq=%u qx=%.5f qy=%.5f qz=%.5f qw=%.5f\n", m.seq, m.qx, m.qy, m.qz, m.qw);
        break;
      }
      case VIO_CAN_OFFSET_VELOCITY: {
        struct vio_can_velocity m;
        vio_can_velocity_decode(f.data, &m);
        printf("VIO_Velocity seq=%u vel_x_mps=%.3f vel_y_mps=%.3f vel_z_mps=%.3f\n", m.seq, m.vel_x_mps, m.vel_y_mps,
               m.vel_z_mps);
        break;
      }
      case VIO_CAN_OFFSET_ANGULAR_RATE: {
        struct vio_can_angular_rate m;
        vio_can_angular_rate_decode(f.data, &m);
        printf("VIO_AngularRate seq=%u rate_x_rps=%.3f rate_y_rps=%.3f rate_z_rps=%.3f\n", m.seq, m.rate_x_rps,
               m.rate_y_rps, m.rate_z_rps);
        break;
      }
      case VIO_CAN_OFFSET_POSE_FD: {
        struct vio_can_pose_fd m;
        vio_can_pose_fd_decode(f.data, &m);
        printf("VIO_PoseFD seq=%u timestamp_us=%llu status=%s p=%.3f,%.3f,%.3f q=%.5f,%.5f,%.5f,%.5f "
               "v=%.3f,%.3f,%.3f w=%.3f,%.3f,%.3f\n",
               m.seq, VIO_CAN_CAST(unsigned long long, m.timestamp_us), status_name(m.status), m.position_m[0],
               m.position_m[1], m.position_m[2], m.q[0], m.q[1], m.q[2], m.q[3], m.vel_mps[0], m.vel_mps[1],
               m.vel_mps[2], m.rate_rps[0], m.rate_rps[1], m.rate_rps[2]);
        note_epoch(m.seq, &last_seq, &epochs, &gaps);
        break;
      }
      case VIO_CAN_OFFSET_COMMAND: {
        struct vio_can_command m;
        vio_can_command_decode(f.data, &m);
        printf("VIO_Command command=%u token=%u len=%u\n", m.command, m.token, f.len);
        break;
      }
      case VIO_CAN_OFFSET_COMMAND_ACK: {
        struct vio_can_command_ack m;
        vio_can_command_ack_decode(f.data, &m);
        printf("VIO_CommandAck command=%u token=%u result=%u\n", m.command, m.token, m.result);
        break;
      }
      case VIO_CAN_OFFSET_WHEEL_SPEED: {
        struct vio_can_wheel_speed m;
        vio_can_wheel_speed_decode(f.data, &m);
        printf("VIO_WheelSpeed speed_mps=%.3f yaw_rate_rps=%.4f counter=%u\n", m.speed_mps, m.yaw_rate_rps,
               m.counter);
        break;
      }
      default:
        printf("unassigned offset 0x%02lx\n", off);
        break;
    }
  }
  printf("summary: lines=%lu vio_frames=%lu other_frames=%lu bad_lines=%lu epochs=%lu seq_gaps=%lu\n", lines, vio,
         other, bad, epochs, gaps);
  return bad == 0 ? 0 : 1;
}
