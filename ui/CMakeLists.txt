# dc3dcd_ui: Qt widgets and VTK views of the studio (dc3dcd-studio). Talks to the engine only through
# core's public headers and includes no <torch/...> header. The studio arrives with its own issue;
# until then this folder only checks that Qt 5.15 and VTK 9 configure on this machine.
message(STATUS "dc3dcd: Qt ${Qt5Widgets_VERSION}, VTK ${VTK_VERSION} found (studio not built yet)")
