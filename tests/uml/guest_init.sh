#!/bin/sh
# PID 1 inside User-Mode Linux (see run_in_uml.sh): bring up vcan0 and the multicast route on loopback,
# run the job's command, and hand its exit status back through /proc/exitcode.
PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export PATH
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
mount -t tmpfs tmp /tmp
mount -t tmpfs run /run
job="$VARIMP_UML_JOB"
rc=125
# The work tree (and the job inside it) first: a tree under /tmp lies below the guest's own tmpfs.
mkdir -p "$VARIMP_UML_TREE" 2>/dev/null
mount -t hostfs -o "$VARIMP_UML_TREE" none "$VARIMP_UML_TREE"
if [ -r "$job/env.sh" ]; then
    . "$job/env.sh"
    if modprobe -d "$job/modroot" vcan && modprobe -d "$job/modroot" can-raw \
        && ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 && ip link set vcan0 up \
        && ip link set lo up && ip route add 224.0.0.0/4 dev lo; then
        bash "$job/cmd.sh"  # written with bash quoting (printf %q) by run_in_uml.sh
        rc=$?
    else
        echo "uml guest: bringing up vcan0 or loopback multicast failed" >&2
    fi
else
    echo "uml guest: no job at '$job'" >&2
fi
echo "$rc" > /proc/exitcode
echo o > /proc/sysrq-trigger
sleep 5
