# The host implementations of the firmware's hal interfaces: replay source, timer trigger,
# candump sink.
syclop_add_test(test_hal_firmware SOURCES test_host_parts.cpp LIBS syclop::hal)
