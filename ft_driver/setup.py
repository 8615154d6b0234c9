from setuptools import find_packages, setup

package_name = 'ft_driver'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='PaXini PX6D six-axis F/T sensor over USB serial at 1 kHz: codec, transports, '
                'a pty emulator with fault injection, and the ft/wrench node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'ft_driver = ft_driver.node:main',
            'ft_sensor_emulator = ft_driver.sensor_emulator:main',
        ],
    },
)
