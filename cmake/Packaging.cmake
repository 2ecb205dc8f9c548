# Install rules for the kiosk files (systemd units, sysusers/tmpfiles, example configuration).
# Included at the end of the top-level CMakeLists.txt. The Debian packages are built from debian/
# (debhelper: scripts/dev package), which installs through these rules and the targets' own.
#
# Component "kiosk" holds the files of this file, so a test can stage them alone
# (cmake --install . --component kiosk) without building every program.
include(GNUInstallDirs)

# Relative to the prefix, or absolute (Debian 12 packages use /lib/systemd/system).
set(ENVMAP_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "systemd system units (relative to the prefix, or absolute)")
set(ENVMAP_SYSUSERS_DIR "lib/sysusers.d" CACHE STRING "sysusers.d snippets, relative to the prefix")
set(ENVMAP_TMPFILES_DIR "lib/tmpfiles.d" CACHE STRING "tmpfiles.d snippets, relative to the prefix")

# The unit names /usr/bin/envmapd, the Debian path. Another prefix gets its own bindir, computed at
# install time so `cmake --install --prefix` and debhelper's /usr staging both write the right path.
install(CODE "
  file(READ \"${PROJECT_SOURCE_DIR}/systemd/envmapd.service\" unit)
  string(REPLACE \"/usr/bin/envmapd\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/envmapd\" unit \"\${unit}\")
  if(IS_ABSOLUTE \"${ENVMAP_SYSTEMD_UNIT_DIR}\")
    set(dir \"\$ENV{DESTDIR}${ENVMAP_SYSTEMD_UNIT_DIR}\")
  else()
    set(dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${ENVMAP_SYSTEMD_UNIT_DIR}\")
  endif()
  message(STATUS \"Installing: \${dir}/envmapd.service\")
  file(WRITE \"\${dir}/envmapd.service\" \"\${unit}\")
" COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.socket DESTINATION ${ENVMAP_SYSTEMD_UNIT_DIR} COMPONENT kiosk)
# The browser thin client and its websockify bridge (client/web/README.md); the unit is not enabled.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd-web.service DESTINATION ${ENVMAP_SYSTEMD_UNIT_DIR} COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/client/web/index.html DESTINATION ${CMAKE_INSTALL_DATADIR}/envmapd/web COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.sysusers DESTINATION ${ENVMAP_SYSUSERS_DIR}
        RENAME envmapd.conf COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.tmpfiles DESTINATION ${ENVMAP_TMPFILES_DIR}
        RENAME envmapd.conf COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd-hugepages.tmpfiles DESTINATION ${ENVMAP_TMPFILES_DIR}
        RENAME envmapd-hugepages.conf COMPONENT kiosk)
# The example, pristine, in the data dir (the Debian package also ships it as the conffile
# /etc/envmapd/envmapd.toml; /usr/share/doc may be stripped by dpkg path-exclude) and in the doc dir.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.toml.example DESTINATION ${CMAKE_INSTALL_DATADIR}/envmapd COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/envmapd.toml.example DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT kiosk)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}
        RENAME README.systemd.md COMPONENT kiosk)
