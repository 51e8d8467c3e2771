# The CAN protocol (checked against board/can/syclop.dbc), the receiver's group assembler and
# the candump log format.
syclop_add_test(test_hal_can
  SOURCES test_can_dbc.cpp test_can_protocol.cpp test_can_group_assembler.cpp test_candump_log.cpp
          dbc_reader.cpp
          can_test_support.cpp
  LIBS syclop::hal)
