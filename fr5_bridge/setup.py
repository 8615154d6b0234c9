from setuptools import find_packages, setup

package_name = 'fr5_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='The one FR5 robot interface: XML-RPC 20003 + 20004 state stream, servo loop.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'fr5_bridge = fr5_bridge.node:main',
            'fr5_payload_identify = fr5_bridge.identify:main',
        ],
    },
)
