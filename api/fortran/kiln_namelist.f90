! SPDX-License-Identifier: Apache-2.0
! Views from Fortran namelist groups, the way solver runs are configured:
!
!   &kiln_view  name = 'side', projection = 'perspective', width = 640, height = 480,
!               eye = 0.5, -2.0, 0.6,  look_at = 0.5, 0.5, 0.5,  step = 0.004,
!               opacity_unit_length = 0.004, shading = .true. /
!   &kiln_view  name = 'top', projection = 'orthographic', eye = 0.5, 0.5, 3.0,
!               up = 0, 1, 0, ortho_height = 1.2 /
!
!   use kiln_namelist
!   call kiln_read_view_namelists('views.nml', views, count, ierr)
!
! Every group is one view, read in order (ids 0, 1, ...); what a group does
! not set keeps kiln's default. Positions and lengths are world units (the
! solver's own). Each group is checked as it is read, as a render would
! check its view: a bad group gives ierr /= 0 and kiln_last_error() names the
! file, the group's number and the reason. Unknown names fail the read (the
! compiler's runtime names the variable in the message). Half-spaces and
! shell radii are taken in order from 1 (a gap is an error, a negative radius
! is refused, not taken for the end of the list); a name longer than
! kiln_view holds is refused, not cut.
module kiln_namelist
  use, intrinsic :: iso_c_binding
  use kiln, only: view_type => kiln_view, kiln_view_init, kiln_view_set_name, kiln_view_set_output_pattern, &
                  KILN_MAX_HALF_SPACES, KILN_MAX_SHELL_RADII, KILN_ERROR_INVALID_ARGUMENT, KILN_ERROR_IO
  implicit none
  private
  public :: kiln_read_view_namelists

  ! The words of kiln's enumerations, indexed by their C values.
  character(16), parameter :: PROJECTION_WORDS(0:5) = [character(16) :: 'perspective', 'orthographic', 'lonlat', &
                                                       'north-pole', 'south-pole', 'sphere']
  character(16), parameter :: PRECISION_WORDS(0:3) = [character(16) :: 'u8', 'u16', 'f16', 'f32']
  character(16), parameter :: RECONSTRUCTION_WORDS(0:2) = [character(16) :: 'trilinear', 'nearest', 'cubic-bspline']
  character(16), parameter :: INTEGRATION_WORDS(0:1) = [character(16) :: 'point-sampled', 'pre-integrated']

  interface
    subroutine c_report(message) bind(C, name="kiln_fortran_report")
      import :: c_char
      character(kind=c_char), intent(in) :: message(*)
    end subroutine
    integer(c_int) function c_check_view(view, context) bind(C, name="kiln_fortran_check_view")
      import :: c_char, c_int, view_type
      type(view_type), intent(in) :: view
      character(kind=c_char), intent(in) :: context(*)
    end function
  end interface

  ! Marks the half-spaces and shell radii a group leaves unset: any value a
  ! user may write, a negative radius or a zero normal included, is passed on
  ! to be checked, not taken for the end of the list.
  real(c_double), parameter :: UNSET = -huge(1d0)

contains

  subroutine kiln_read_view_namelists(path, views, count, ierr)
    character(*), intent(in) :: path
    type(view_type), intent(inout) :: views(:)
    integer, intent(out) :: count
    integer, intent(out), optional :: ierr

    ! The group's variables: kiln_view's fields under their own names, with
    ! the enumerations as words.
    ! Longer than kiln_view's fields, so a name too long is refused, not cut.
    character(256) :: name, renderer
    character(512) :: output_pattern
    character(16) :: projection, precision, reconstruction, integration
    integer :: width, height
    real(c_double) :: eye(3), look_at(3), up(3), vertical_fov_degrees, ortho_height, step, opacity_unit_length
    real(c_double) :: near_distance, far_distance, clip_lo(3), clip_hi(3), early_termination
    real(c_float) :: background(4)
    real(c_double) :: half_space_normal(3, KILN_MAX_HALF_SPACES), half_space_point(3, KILN_MAX_HALF_SPACES)
    real(c_double) :: sphere_centre(3), sphere_inner, sphere_outer, shell_radii(KILN_MAX_SHELL_RADII)
    logical :: opacity_correction, shading, headlight, maximum_intensity
    real(c_double) :: light_direction(3), cue_near, cue_far, highlight_width, max_error
    real(c_float) :: ambient, diffuse, specular, shininess, depth_cue, highlight(4)
    namelist /kiln_view/ name, renderer, output_pattern, projection, precision, reconstruction, width, height, &
      eye, look_at, up, vertical_fov_degrees, ortho_height, step, opacity_unit_length, near_distance, &
      far_distance, clip_lo, clip_hi, early_termination, background, half_space_normal, half_space_point, &
      sphere_centre, sphere_inner, sphere_outer, shell_radii, opacity_correction, shading, headlight, &
      maximum_intensity, light_direction, cue_near, cue_far, highlight_width, ambient, diffuse, specular, &
      shininess, depth_cue, highlight, integration, max_error

    type(view_type) :: v
    integer :: unit, ios, i
    character(256) :: why
    character(512) :: message, context

    count = 0
    if (present(ierr)) ierr = 0
    open (newunit=unit, file=path, status='old', action='read', iostat=ios, iomsg=why)
    if (ios /= 0) then
      call report(KILN_ERROR_IO, trim(path) // ': cannot open: ' // trim(why))
      return
    end if
    do
      call kiln_view_init(v)
      call from_view(v)
      read (unit, nml=kiln_view, iostat=ios, iomsg=why)
      if (is_iostat_end(ios)) exit
      if (ios /= 0) then
        write (message, '(a,a,i0,a,a)') trim(path), ': &kiln_view group ', count + 1, ': ', trim(why)
        call report(KILN_ERROR_INVALID_ARGUMENT, message)
        exit
      end if
      if (count == size(views)) then
        write (message, '(a,a,i0,a)') trim(path), ': more than ', size(views), ' &kiln_view groups'
        call report(KILN_ERROR_INVALID_ARGUMENT, message)
        exit
      end if
      write (context, '(a,a,i0)') trim(path), ': &kiln_view group ', count + 1
      if (.not. into_view(v, why)) then
        call report(KILN_ERROR_INVALID_ARGUMENT, trim(context) // ': ' // trim(why))
        exit
      end if
      v%id = count
      ios = c_check_view(v, trim(context) // c_null_char)
      if (ios /= 0) then
        if (present(ierr)) ierr = ios
        exit
      end if
      count = count + 1
      views(count) = v
    end do
    close (unit)

  contains

    subroutine report(status, text)
      integer, intent(in) :: status
      character(*), intent(in) :: text
      call c_report(trim(text) // c_null_char)
      if (present(ierr)) ierr = status
    end subroutine

    ! The group's variables from a view (kiln's defaults before each group).
    subroutine from_view(d)
      type(view_type), intent(in) :: d
      name = from_chars(d%name)
      renderer = from_chars(d%renderer)
      output_pattern = from_chars(d%output_pattern)
      projection = PROJECTION_WORDS(d%projection)
      precision = PRECISION_WORDS(d%precision)
      reconstruction = RECONSTRUCTION_WORDS(d%reconstruction)
      integration = INTEGRATION_WORDS(d%integration)
      max_error = d%max_error
      width = d%width
      height = d%height
      eye = d%eye
      look_at = d%look_at
      up = d%up
      vertical_fov_degrees = d%vertical_fov_degrees
      ortho_height = d%ortho_height
      step = d%step
      opacity_unit_length = d%opacity_unit_length
      near_distance = d%near_distance
      far_distance = d%far_distance
      clip_lo = d%clip_lo
      clip_hi = d%clip_hi
      early_termination = d%early_termination
      background = d%background
      half_space_normal = UNSET
      half_space_point = UNSET
      sphere_centre = d%sphere_centre
      sphere_inner = d%sphere_inner
      sphere_outer = d%sphere_outer
      shell_radii = UNSET
      opacity_correction = d%opacity_correction == 1
      shading = d%shading == 1
      headlight = d%headlight == 1
      maximum_intensity = d%maximum_intensity == 1
      light_direction = d%light_direction
      cue_near = d%cue_near
      cue_far = d%cue_far
      highlight_width = d%highlight_width
      ambient = d%ambient
      diffuse = d%diffuse
      specular = d%specular
      shininess = d%shininess
      depth_cue = d%depth_cue
      highlight = d%highlight
    end subroutine

    logical function into_view(d, error)
      type(view_type), intent(inout) :: d
      character(*), intent(out) :: error
      integer :: code
      into_view = .false.
      error = ''
      code = word_index(projection, PROJECTION_WORDS)
      if (code < 0) then
        error = "projection '" // trim(projection) // "'; expected perspective, orthographic, lonlat, " // &
                "north-pole, south-pole or sphere"
        return
      end if
      d%projection = code
      code = word_index(precision, PRECISION_WORDS)
      if (code < 0) then
        error = "precision '" // trim(precision) // "'; expected u8, u16, f16 or f32"
        return
      end if
      d%precision = code
      code = word_index(reconstruction, RECONSTRUCTION_WORDS)
      if (code < 0) then
        error = "reconstruction '" // trim(reconstruction) // "'; expected trilinear, nearest or cubic-bspline"
        return
      end if
      d%reconstruction = code
      code = word_index(integration, INTEGRATION_WORDS)
      if (code < 0) then
        error = "integration '" // trim(integration) // "'; expected point-sampled or pre-integrated"
        return
      end if
      d%integration = code
      d%max_error = max_error
      if (too_long(name, 'name', size(d%name), error) .or. too_long(renderer, 'renderer', size(d%renderer), error) &
          .or. too_long(output_pattern, 'output_pattern', size(d%output_pattern), error)) return
      call kiln_view_set_name(d, name)
      call kiln_view_set_output_pattern(d, output_pattern)
      call set_chars(renderer, d%renderer)
      d%width = width
      d%height = height
      d%eye = eye
      d%look_at = look_at
      d%up = up
      d%vertical_fov_degrees = vertical_fov_degrees
      d%ortho_height = ortho_height
      d%step = step
      d%opacity_unit_length = opacity_unit_length
      d%near_distance = near_distance
      d%far_distance = far_distance
      d%clip_lo = clip_lo
      d%clip_hi = clip_hi
      d%early_termination = early_termination
      d%background = background
      d%half_space_count = 0
      do i = 1, KILN_MAX_HALF_SPACES
        if (all(half_space_normal(:, i) == UNSET) .and. all(half_space_point(:, i) == UNSET)) cycle
        if (any(half_space_normal(:, i) == UNSET) .or. any(half_space_point(:, i) == UNSET)) then
          write (error, '(a,i0,a,i0,a,i0,a)') 'half-space ', i, ': expected all three components of ' // &
            'half_space_normal(:, ', i, ') and of half_space_point(:, ', i, ')'
          return
        end if
        if (d%half_space_count /= i - 1) then
          write (error, '(a,i0,a,i0,a)') 'half-space ', i, ' is set but half-space ', d%half_space_count + 1, &
            ' is not; expected them in order from 1'
          return
        end if
        d%half_space_count = i
        d%half_space_normal(:, i) = half_space_normal(:, i)
        d%half_space_point(:, i) = half_space_point(:, i)
      end do
      d%sphere_centre = sphere_centre
      d%sphere_inner = sphere_inner
      d%sphere_outer = sphere_outer
      d%shell_count = 0
      do i = 1, KILN_MAX_SHELL_RADII
        if (shell_radii(i) == UNSET) cycle
        if (d%shell_count /= i - 1) then
          write (error, '(a,i0,a,i0,a)') 'shell_radii(', i, ') is set but shell_radii(', d%shell_count + 1, &
            ') is not; expected the radii in order from 1'
          return
        end if
        d%shell_count = i
        d%shell_radii(i) = shell_radii(i)
      end do
      d%opacity_correction = merge(1, 0, opacity_correction)
      d%shading = merge(1, 0, shading)
      d%headlight = merge(1, 0, headlight)
      d%maximum_intensity = merge(1, 0, maximum_intensity)
      d%light_direction = light_direction
      d%cue_near = cue_near
      d%cue_far = cue_far
      d%highlight_width = highlight_width
      d%ambient = ambient
      d%diffuse = diffuse
      d%specular = specular
      d%shininess = shininess
      d%depth_cue = depth_cue
      d%highlight = highlight
      into_view = .true.
    end function

  end subroutine

  ! Whether `text` (a value of `field`) leaves no room for the C string's NUL
  ! in `capacity` bytes; says so in `error`.
  logical function too_long(text, field, capacity, error)
    character(*), intent(in) :: text, field
    integer, intent(in) :: capacity
    character(*), intent(inout) :: error
    too_long = len_trim(text) > capacity - 1
    if (too_long) write (error, '(a,a,i0,a,i0)') field, ' has ', len_trim(text), ' characters; expected at most ', &
      capacity - 1
  end function

  ! The C value of `word` in an enumeration's words, or -1.
  integer function word_index(word, words)
    character(*), intent(in) :: word
    character(16), intent(in) :: words(0:)
    integer :: code
    word_index = -1
    do code = 0, ubound(words, 1)
      if (trim(adjustl(word)) == trim(words(code))) then
        word_index = code
        return
      end if
    end do
  end function

  function from_chars(chars) result(text)
    character(kind=c_char), intent(in) :: chars(:)
    character(len=size(chars)) :: text
    integer :: i
    text = ''
    do i = 1, size(chars)
      if (chars(i) == c_null_char) exit
      text(i:i) = chars(i)
    end do
  end function

  subroutine set_chars(text, chars)
    character(*), intent(in) :: text
    character(kind=c_char), intent(out) :: chars(:)
    integer :: i
    chars = c_null_char
    do i = 1, min(len_trim(text), size(chars) - 1)
      chars(i) = text(i:i)
    end do
  end subroutine

end module kiln_namelist
