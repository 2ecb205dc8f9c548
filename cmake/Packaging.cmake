# Install rules for the kiosk files (systemd units, sysusers/tmpfiles, example configuration) and the
# CPack DEB package. Included at the end of the top-level CMakeLists.txt so every target's own install
# rules (envmapd, libraries, headers) are already declared.
#
# Component "kiosk" holds the files of this file, so a test can stage them alone
# (cmake --install . --component kiosk) without building every program.
include(GNUInstallDirs)

set(ENVMAP_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "systemd system units, relative to the prefix")
set(ENVMAP_SYSUSERS_DIR "lib/sysusers.d" CACHE STRING "sysusers.d snippets, relative to the prefix")
set(ENVMAP_TMPFILES_DIR "lib/tmpfiles.d" CACHE STRING "tmpfiles.d snippets, relative to the prefix")

# The unit names /usr/bin/envmapd, the Debian path. Another prefix gets its own bindir, computed at
# install time so `cmake --install --prefix` and CPack's /usr staging both write the right path.
install(CODE "
  file(READ \"${PROJECT_SOURCE_DIR}/systemd/envmapd.service\" unit)
  string(REPLACE \"/usr/bin/envmapd\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/envmapd\" unit \"\${unit}\")
  set(dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${ENVMAP_SYSTEMD_UNIT_DIR}\")
  message(STATUS \"Installing: \${dir}/envmapd.service\")
  file(WRITE \"\${dir}/envmapd.service\" \"\${unit}\")
" COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.socket DESTINATION ${ENVMAP_SYSTEMD_UNIT_DIR} COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.sysusers DESTINATION ${ENVMAP_SYSUSERS_DIR}
        RENAME envmapd.conf COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.tmpfiles DESTINATION ${ENVMAP_TMPFILES_DIR}
        RENAME envmapd.conf COMPONENT kiosk)
# The example lives in the data dir (postinst copies it to /etc/envmapd/envmapd.toml when that is
# missing: /usr/share/doc may be stripped by dpkg path-exclude) and, for people, in the doc dir.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.toml.example DESTINATION ${CMAKE_INSTALL_DATADIR}/envmapd COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.toml.example DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}
        RENAME README.systemd.md COMPONENT kiosk)

# ---- CPack: one envmapd .deb -------------------------------------------------------------------
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "envmapd")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_VENDOR "envmapd")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "headless omnidirectional environment-mapping render daemon for kiosks")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "envmapd maintainers <envmapd@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION "graphics")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
# Library dependencies come from dpkg-shlibdeps on the installed binaries; the maintainer scripts need
# systemd-sysusers/systemd-tmpfiles (systemd) and deb-systemd-helper (init-system-helpers).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, init-system-helpers (>= 1.52)")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/cmake/debian/postinst
    ${PROJECT_SOURCE_DIR}/cmake/debian/prerm
    ${PROJECT_SOURCE_DIR}/cmake/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
