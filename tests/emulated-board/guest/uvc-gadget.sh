# Shell helpers (sourced) for a USB Video Class gadget made through configfs (libcomposite,
# usb_f_uvc): one configuration, one UVC function with one uncompressed format (YUY2) of one frame
# size and one frame interval, which uvc_feed then serves.

gadgetDir=/sys/kernel/config/usb_gadget/syclopcam

# uvcGadgetCreate WIDTH HEIGHT INTERVAL_100NS MAXPACKET: the gadget, not yet bound to a UDC.
uvcGadgetCreate() {
  width=$1 height=$2 interval=$3 maxpacket=$4
  modprobe libcomposite
  modprobe usb_f_uvc
  grep -q configfs /proc/mounts || mount -t configfs none /sys/kernel/config
  mkdir "$gadgetDir"
  cd "$gadgetDir"
  echo 0x1d6b >idVendor   # Linux Foundation
  echo 0x0104 >idProduct  # Multifunction Composite Gadget
  echo 0x0200 >bcdUSB
  # A device of class "Miscellaneous, IAD": the UVC function groups its two interfaces with an
  # interface association descriptor, which a host needs to see announced.
  echo 0xef >bDeviceClass
  echo 0x02 >bDeviceSubClass
  echo 0x01 >bDeviceProtocol
  mkdir strings/0x409
  echo "SYCLOP" >strings/0x409/manufacturer
  echo "SYCLOP emulated camera" >strings/0x409/product
  echo "0001" >strings/0x409/serialnumber
  mkdir configs/c.1
  mkdir configs/c.1/strings/0x409
  echo "UVC" >configs/c.1/strings/0x409/configuration
  f=functions/uvc.0
  mkdir "$f"
  mkdir "$f/control/header/h"
  ln -s "$gadgetDir/$f/control/header/h" "$f/control/class/fs/h"
  ln -s "$gadgetDir/$f/control/header/h" "$f/control/class/ss/h"
  frame="$f/streaming/uncompressed/u/${height}p"
  mkdir -p "$frame"
  echo "$width" >"$frame/wWidth"
  echo "$height" >"$frame/wHeight"
  bytes=$((width * height * 2))
  bits=$((bytes * 8 * 10000000 / interval))
  echo "$bytes" >"$frame/dwMaxVideoFrameBufferSize"
  echo "$bits" >"$frame/dwMinBitRate"
  echo "$bits" >"$frame/dwMaxBitRate"
  echo "$interval" >"$frame/dwDefaultFrameInterval"
  echo "$interval" >"$frame/dwFrameInterval"
  mkdir "$f/streaming/header/h"
  ln -s "$gadgetDir/$f/streaming/uncompressed/u" "$f/streaming/header/h/u"
  for speed in fs hs ss; do
    ln -s "$gadgetDir/$f/streaming/header/h" "$f/streaming/class/$speed/h"
  done
  echo "$maxpacket" >"$f/streaming_maxpacket"
  ln -s "$gadgetDir/$f" configs/c.1/uvc.0
  cd /
}

# uvcGadgetBind UDC: binds the gadget to a USB device controller (usbip-vudc.0, dummy_udc.0).
uvcGadgetBind() {
  echo "$1" >"$gadgetDir/UDC"
}

uvcGadgetUnbind() {
  echo "" >"$gadgetDir/UDC"
}

# uvcGadgetNode: the gadget's V4L2 output node (/dev/videoN), the one whose sysfs device is the
# UDC's gadget rather than a capture driver.
uvcGadgetNode() {
  for n in /sys/class/video4linux/video*; do
    if [ -e "$n/device/../UDC" ] || readlink "$n/device" | grep -q gadget; then
      echo "/dev/${n##*/}"
      return 0
    fi
  done
  return 1
}
